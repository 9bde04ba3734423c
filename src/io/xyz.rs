//! XYZ point reader: one point per line, `x y z` or `x y z nx ny nz`, separated by whitespace
//! or commas; `#` starts a comment; every data line has the column count of the first.

use super::error::{Location, ReadErrorKind};
use super::text::{decode_line, parse_f64, text_body, Lines};
use super::Builder;

type Fail = (Location, ReadErrorKind);

pub(crate) fn read(bytes: &[u8], b: &mut Builder) -> Result<(), Fail> {
    let body = text_body(bytes).map_err(|k| (Location::Byte(0), k))?;
    let mut columns = 0usize;
    let mut v = [0.0f64; 6];
    for (ln, raw) in Lines::new(body) {
        let at = |k| (Location::Line(ln), k);
        let line = decode_line(raw).map_err(at)?;
        let mut n = 0;
        for t in line
            .split(|c: char| c.is_ascii_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
        {
            let x = parse_f64(t).map_err(at)?;
            if n < 6 {
                v[n] = x;
            }
            n += 1;
        }
        if n == 0 {
            continue;
        }
        if columns == 0 {
            if n != 3 && n != 6 {
                return Err(at(ReadErrorKind::Syntax(format!(
                    "{n} columns; expected 3 (x y z) or 6 (x y z nx ny nz)"
                ))));
            }
            columns = n;
        } else if n != columns {
            return Err(at(ReadErrorKind::Syntax(format!(
                "{n} columns, but the first data line has {columns}"
            ))));
        }
        let normal = (columns == 6).then(|| [v[3], v[4], v[5]]);
        b.vertex([v[0], v[1], v[2]], normal).map_err(at)?;
    }
    Ok(())
}
