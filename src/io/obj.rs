//! Wavefront OBJ reader (this crate's own; see the module docs of [`crate::io`] for why not
//! tobj).
//!
//! Reads `v x y z [w | r g b | w r g b]` and `f v1[/vt[/vn]] v2... ` statements. Index `k > 0`
//! is vertex `k - 1` (1-based); `k < 0` counts back from the last vertex read so far (`-1` is
//! the latest); `0` is an error. Positive indices may point forward (checked once the whole file
//! is read). `l` and `p` statements are counted and skipped; `vn`, `vt`, `g`, `o`, `s`,
//! `usemtl`, `mtllib` and other statements are ignored. Comments start with `#`.

use super::error::{Location, ReadErrorKind};
use super::text::{decode_line, parse_f64, parse_i64, text_body, Lines};
use super::Builder;

type Fail = (Location, ReadErrorKind);

pub(crate) fn read(bytes: &[u8], b: &mut Builder) -> Result<(), Fail> {
    let body = text_body(bytes).map_err(|k| (Location::Byte(0), k))?;
    let mut idx: Vec<u32> = Vec::new();
    // Positive indices beyond the vertices read so far: (line, index as written).
    let mut forward: Vec<(usize, i64)> = Vec::new();
    for (ln, raw) in Lines::new(body) {
        let at = |k| (Location::Line(ln), k);
        let line = decode_line(raw).map_err(at)?;
        let mut tokens = line.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let mut xyz = [0.0; 3];
                let mut count = 0;
                for t in tokens {
                    let x = parse_f64(t).map_err(at)?;
                    if count < 3 {
                        xyz[count] = x;
                    }
                    count += 1;
                }
                if !(3..=7).contains(&count) {
                    return Err(at(ReadErrorKind::Syntax(format!(
                        "a `v` statement has {count} numbers; expected 3 to 7 (x y z [w] [r g b])"
                    ))));
                }
                b.vertex(xyz, None).map_err(at)?;
            }
            "f" => {
                idx.clear();
                let so_far = b.vertex_count() as i64;
                for t in tokens {
                    let first = t.split('/').next().unwrap_or(t);
                    let k = parse_i64(first).map_err(at)?;
                    let i = match k {
                        0 => return Err(at(ReadErrorKind::IndexZero)),
                        k if k < 0 => {
                            let i = so_far + k;
                            if i < 0 {
                                return Err(at(ReadErrorKind::IndexOutOfRange {
                                    index: k,
                                    available: so_far as u64,
                                    context:
                                        "read so far (negative indices count back from the latest)",
                                }));
                            }
                            i
                        }
                        k => {
                            if k > so_far {
                                if k >= u32::MAX as i64 {
                                    return Err(at(ReadErrorKind::IndexOutOfRange {
                                        index: k,
                                        available: so_far as u64,
                                        context: "read so far",
                                    }));
                                }
                                forward.push((ln, k));
                            }
                            k - 1
                        }
                    };
                    idx.push(i as u32);
                }
                b.polygon(&idx).map_err(at)?;
            }
            "l" | "p" => b.notes.ignored_elements += 1,
            _ => {}
        }
    }
    let total = b.vertex_count() as i64;
    if let Some(&(ln, k)) = forward.iter().find(|&&(_, k)| k > total) {
        return Err((
            Location::Line(ln),
            ReadErrorKind::IndexOutOfRange {
                index: k,
                available: total as u64,
                context: "in the file",
            },
        ));
    }
    Ok(())
}
