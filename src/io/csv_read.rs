//! Reading a numeric CSV table back: the output of `curvest estimate` (DESIGN.md §2) or any
//! table with a header line and one row per vertex, to colour a picture by one of its columns.

use super::error::{clip, Location, ReadError, ReadErrorKind};
use std::path::Path;

/// A CSV table of numbers: named columns of equal length, empty fields as `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    /// The header's names, in order.
    pub names: Vec<String>,
    /// One vector per column, one entry per data row.
    pub columns: Vec<Vec<Option<f64>>>,
}

impl CsvTable {
    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The column called `name`, if any.
    pub fn column(&self, name: &str) -> Option<&[Option<f64>]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }
}

/// Parses CSV text: a header line of comma-separated names, then rows with as many fields,
/// each empty or a finite number; columns whose name appears in `text_columns` (such as
/// `status`) are skipped (read as `None`). Blank lines at the end are ignored; `path` is used
/// in error messages only.
///
/// ```
/// use curvest::io::read_csv_str;
/// let t = read_csv_str("k1,k2,status\n1,0.5,ok\n,,no-normal\n", "r.csv".as_ref(), &["status"]).unwrap();
/// assert_eq!(t.column("k2").unwrap(), &[Some(0.5), None]);
/// assert!(read_csv_str("k1\nx\n", "r.csv".as_ref(), &[]).unwrap_err().to_string().contains("line 2"));
/// ```
///
/// # Errors
/// A [`ReadError`] naming the file, the line and the problem: an empty file, an empty or
/// repeated header name, a row with the wrong number of fields, a field that is not a number
/// or not finite (with its column's name).
pub fn read_csv_str(text: &str, path: &Path, text_columns: &[&str]) -> Result<CsvTable, ReadError> {
    let err = |line: usize, kind: ReadErrorKind| {
        ReadError::new(
            path,
            if line == 0 {
                Location::File
            } else {
                Location::Line(line)
            },
            kind,
        )
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let Some((_, header)) = lines.next() else {
        return Err(err(0, ReadErrorKind::Empty));
    };
    let names: Vec<String> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    for (k, n) in names.iter().enumerate() {
        if n.is_empty() {
            return Err(err(
                1,
                ReadErrorKind::Syntax(format!("header field {} is empty", k + 1)),
            ));
        }
        if names[..k].contains(n) {
            return Err(err(
                1,
                ReadErrorKind::Syntax(format!("header name `{}` is repeated", clip(n))),
            ));
        }
    }
    let skip: Vec<bool> = names
        .iter()
        .map(|n| text_columns.contains(&n.as_str()))
        .collect();
    let mut columns = vec![Vec::new(); names.len()];
    let rest: Vec<(usize, &str)> = lines.collect();
    let last = rest
        .iter()
        .rposition(|(_, l)| !l.trim().is_empty())
        .map_or(0, |i| i + 1);
    for &(ln, line) in &rest[..last] {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != names.len() {
            return Err(err(
                ln,
                ReadErrorKind::Syntax(format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    names.len()
                )),
            ));
        }
        for (k, f) in fields.iter().enumerate() {
            let f = f.trim();
            let v = if f.is_empty() || skip[k] {
                None
            } else {
                let x: f64 = f.parse().map_err(|_| {
                    err(
                        ln,
                        ReadErrorKind::Syntax(format!(
                            "column `{}`: `{}` is not a number",
                            names[k],
                            clip(f)
                        )),
                    )
                })?;
                if !x.is_finite() {
                    return Err(err(
                        ln,
                        ReadErrorKind::Syntax(format!(
                            "column `{}`: `{}` is not finite",
                            names[k],
                            clip(f)
                        )),
                    ));
                }
                Some(x)
            };
            columns[k].push(v);
        }
    }
    Ok(CsvTable { names, columns })
}

/// Reads the CSV file at `path` with [`read_csv_str`].
pub fn read_csv_path(path: &Path, text_columns: &[&str]) -> Result<CsvTable, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError::new(path, Location::File, e.into()))?;
    if bytes.is_empty() {
        return Err(ReadError::new(path, Location::File, ReadErrorKind::Empty));
    }
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        ReadError::new(path, Location::Line(line), ReadErrorKind::NotUtf8)
    })?;
    read_csv_str(text, path, text_columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line_and_the_column() {
        let p: &Path = "v.csv".as_ref();
        let e = read_csv_str("a,b\n1,2\n3\n", p, &[]).unwrap_err();
        assert_eq!(e.to_string(), "v.csv: line 3: 1 fields, the header has 2");
        let e = read_csv_str("a,b\n1,inf\n", p, &[]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "v.csv: line 2: column `b`: `inf` is not finite"
        );
        let e = read_csv_str("a,a\n", p, &[]).unwrap_err();
        assert!(e
            .to_string()
            .contains("line 1: header name `a` is repeated"));
        assert!(read_csv_str("", p, &[]).is_err());
        let t = read_csv_str("a,s\n1,ok\n\n\n", p, &["s"]).unwrap();
        assert_eq!(t.rows(), 1);
        assert_eq!(t.column("s").unwrap(), &[None]);
        assert!(t.column("zz").is_none());
    }
}
