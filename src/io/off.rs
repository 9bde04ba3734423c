//! OFF reader: an optional header keyword (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, ...; the
//! 4-D `4OFF` and `nOFF` variants are refused), the counts `#V #F [#E]` (on the keyword's line
//! or the next), `#V` vertex lines `x y z [nx ny nz] [colour] [s t]`, then `#F` face lines
//! `n i1 ... in [colour]` with 0-based indices. `#` starts a comment; blank lines are skipped.
//! Normals are kept for `N` variants; colours on vertex and face lines are read and discarded.

use super::error::{Location, ReadErrorKind};
use super::text::{decode_line, parse_count, parse_f64, parse_i64, text_body, Lines};
use super::Builder;

type Fail = (Location, ReadErrorKind);

/// The next non-blank line (comments removed): `(line number, content)`.
fn next_significant<'a>(lines: &mut Lines<'a>) -> Result<Option<(usize, &'a str)>, Fail> {
    for (ln, raw) in lines.by_ref() {
        let s = decode_line(raw).map_err(|k| (Location::Line(ln), k))?;
        if !s.trim().is_empty() {
            return Ok(Some((ln, s)));
        }
    }
    Ok(None)
}

pub(crate) fn read(bytes: &[u8], b: &mut Builder) -> Result<(), Fail> {
    let body = text_body(bytes).map_err(|k| (Location::Byte(0), k))?;
    let mut lines = Lines::new(body);
    let eof = |lines: &Lines, what: String| {
        (
            Location::Line(lines.line().max(1)),
            ReadErrorKind::Truncated(what),
        )
    };
    let Some((ln, first)) = next_significant(&mut lines)? else {
        return Err((Location::File, ReadErrorKind::NoVertices));
    };
    let mut tokens: Vec<&str> = first.split_ascii_whitespace().collect();
    let mut normals = false;
    let mut count_line = ln;
    if let Some(kw) = tokens.first().and_then(|t| t.strip_suffix("OFF")) {
        if kw.contains('4') || kw.contains('n') {
            return Err((
                Location::Line(ln),
                ReadErrorKind::Syntax(format!("`{kw}OFF` (non-3D vertices) is not supported")),
            ));
        }
        normals = kw.contains('N');
        tokens.remove(0);
        if tokens.is_empty() {
            let Some((ln2, s)) = next_significant(&mut lines)? else {
                return Err(eof(
                    &lines,
                    "no vertex and face counts after the header".into(),
                ));
            };
            tokens = s.split_ascii_whitespace().collect();
            count_line = ln2;
        }
    }
    let at = |k| (Location::Line(count_line), k);
    if tokens.len() < 2 {
        return Err(at(ReadErrorKind::Syntax(
            "expected the counts `#vertices #faces [#edges]`".into(),
        )));
    }
    let nv = parse_count(tokens[0]).map_err(at)?;
    let nf = parse_count(tokens[1]).map_err(at)?;
    // Each vertex line takes at least 6 bytes ("0 0 0\n"), each face line 8 ("3 0 1 2\n").
    let needed = nv as u128 * 6 + nf as u128 * 8;
    let remaining = lines.remaining() as u64;
    if needed > remaining as u128 + 1 {
        return Err(at(ReadErrorKind::CountExceedsData {
            element: "vertex and face".into(),
            count: nv.saturating_add(nf),
            needed,
            remaining,
        }));
    }
    b.reserve(nv as usize, nf as usize, normals);
    let width = if normals { 6 } else { 3 };
    for k in 0..nv {
        let Some((ln, s)) = next_significant(&mut lines)? else {
            return Err(eof(&lines, format!("expected {nv} vertices, found {k}")));
        };
        let at = |k| (Location::Line(ln), k);
        let mut v = [0.0f64; 6];
        let mut n = 0;
        for t in s.split_ascii_whitespace() {
            let x = parse_f64(t).map_err(at)?;
            if n < 6 {
                v[n] = x;
            }
            n += 1;
        }
        if n < width {
            return Err(at(ReadErrorKind::Syntax(format!(
                "a vertex line has {n} numbers; expected at least {width}"
            ))));
        }
        let normal = normals.then(|| [v[3], v[4], v[5]]);
        b.vertex([v[0], v[1], v[2]], normal).map_err(at)?;
    }
    let mut idx: Vec<u32> = Vec::new();
    for k in 0..nf {
        let Some((ln, s)) = next_significant(&mut lines)? else {
            return Err(eof(&lines, format!("expected {nf} faces, found {k}")));
        };
        let at = |k| (Location::Line(ln), k);
        let mut tokens = s.split_ascii_whitespace();
        let n = parse_count(tokens.next().unwrap_or("")).map_err(at)?;
        if n < 3 {
            return Err(at(ReadErrorKind::FaceTooSmall(n)));
        }
        idx.clear();
        for _ in 0..n {
            let Some(t) = tokens.next() else {
                return Err(at(ReadErrorKind::Syntax(format!(
                    "the face announces {n} vertices but lists {}",
                    idx.len()
                ))));
            };
            let i = parse_i64(t).map_err(at)?;
            if i < 0 {
                return Err(at(ReadErrorKind::NegativeIndex(i)));
            }
            if i as u64 >= nv {
                return Err(at(ReadErrorKind::IndexOutOfRange {
                    index: i,
                    available: nv,
                    context: "in the file",
                }));
            }
            idx.push(i as u32);
        }
        // The rest of the line is an optional colour: check it is numeric, then discard it.
        for t in tokens {
            parse_f64(t).map_err(at)?;
        }
        b.polygon(&idx).map_err(at)?;
    }
    Ok(())
}
