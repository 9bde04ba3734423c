//! PLY reader (ASCII, binary little endian, binary big endian).
//!
//! The header is parsed in full; the `vertex` element must have scalar `x`, `y`, `z` (any
//! numeric type) and may have `nx`, `ny`, `nz`; the `face` element must have an integer list
//! `vertex_indices` (or `vertex_index`). Other properties and elements are read past (other
//! elements are counted in [`super::LoadNotes::ignored_elements`]). Before reading an element
//! the reader checks that the declared count fits in the bytes that remain (at the element's
//! smallest record size), so a huge count fails fast and nothing is reserved beyond the data.
//! Binary records are decoded directly from the file's bytes, with no per-record allocation.

use super::error::{Location, ReadErrorKind};
use super::text::{decode_line, parse_count, parse_f64, parse_i64, Lines};
use super::Builder;

type Fail = (Location, ReadErrorKind);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropType {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    ty: PropType,
}

#[derive(Clone, Debug)]
struct ElementDef {
    name: String,
    count: u64,
    props: Vec<Property>,
    /// Header line declaring the element.
    line: usize,
}

impl ElementDef {
    /// Bytes of the smallest binary record (lists empty).
    fn min_binary_size(&self) -> u128 {
        self.props
            .iter()
            .map(|p| match p.ty {
                PropType::Scalar(s) => s.size(),
                PropType::List { count, .. } => count.size(),
            } as u128)
            .sum()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// What the reader extracts from each record of the vertex or face element.
#[derive(Clone, Copy, Debug)]
enum Role {
    Vertex {
        xyz: [usize; 3],
        normal: Option<[usize; 3]>,
    },
    Face {
        list: usize,
    },
    Other,
}

fn header_err(line: usize, msg: impl Into<String>) -> Fail {
    (Location::Line(line), ReadErrorKind::BadHeader(msg.into()))
}

struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
}

fn parse_header(lines: &mut Lines) -> Result<Header, Fail> {
    let mut encoding = None;
    let mut elements: Vec<ElementDef> = Vec::new();
    match lines.next() {
        Some((_, b"ply")) => {}
        _ => {
            return Err((
                Location::Line(1),
                ReadErrorKind::FormatMismatch {
                    expected: "PLY",
                    found: "does not start with the line `ply`".into(),
                },
            ))
        }
    }
    loop {
        let Some((ln, raw)) = lines.next() else {
            return Err((
                Location::Line(lines.line()),
                ReadErrorKind::Truncated("the header has no `end_header` line".into()),
            ));
        };
        if raw.contains(&0) {
            return Err((Location::Line(ln), ReadErrorKind::NulByte));
        }
        let s =
            std::str::from_utf8(raw).map_err(|_| (Location::Line(ln), ReadErrorKind::NotUtf8))?;
        let t: Vec<&str> = s.split_ascii_whitespace().collect();
        match t.first().copied() {
            None => {}
            Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match t.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    other => {
                        return Err(header_err(
                            ln,
                            format!("unknown format `{}`", other.unwrap_or("")),
                        ))
                    }
                });
                if t.get(2).copied() != Some("1.0") {
                    return Err(header_err(ln, "expected version 1.0 after the format"));
                }
            }
            Some("element") => {
                if t.len() != 3 {
                    return Err(header_err(ln, "expected `element NAME COUNT`"));
                }
                let count = parse_count(t[2]).map_err(|k| (Location::Line(ln), k))?;
                if elements.iter().any(|e| e.name == t[1]) {
                    return Err(header_err(ln, format!("element `{}` declared twice", t[1])));
                }
                elements.push(ElementDef {
                    name: t[1].to_string(),
                    count,
                    props: Vec::new(),
                    line: ln,
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(header_err(ln, "a property before any element"));
                };
                let bad_type = |s: &str| header_err(ln, format!("unknown property type `{s}`"));
                let (ty, name) = if t.get(1).copied() == Some("list") {
                    if t.len() != 5 {
                        return Err(header_err(
                            ln,
                            "expected `property list COUNT_TYPE ITEM_TYPE NAME`",
                        ));
                    }
                    let count = Scalar::parse(t[2]).ok_or_else(|| bad_type(t[2]))?;
                    let item = Scalar::parse(t[3]).ok_or_else(|| bad_type(t[3]))?;
                    if !count.is_int() {
                        return Err(header_err(
                            ln,
                            "a list's count type must be an integer type",
                        ));
                    }
                    (PropType::List { count, item }, t[4])
                } else {
                    if t.len() != 3 {
                        return Err(header_err(ln, "expected `property TYPE NAME`"));
                    }
                    (
                        PropType::Scalar(Scalar::parse(t[1]).ok_or_else(|| bad_type(t[1]))?),
                        t[2],
                    )
                };
                el.props.push(Property {
                    name: name.to_string(),
                    ty,
                });
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(header_err(
                    ln,
                    format!("unknown header keyword `{}`", super::error::clip(other)),
                ))
            }
        }
    }
    let encoding = encoding.ok_or_else(|| header_err(lines.line(), "no `format` line"))?;
    Ok(Header { encoding, elements })
}

fn roles(h: &Header) -> Result<(Vec<Role>, u64), Fail> {
    let mut vertex_count = None;
    let mut roles = Vec::with_capacity(h.elements.len());
    for e in &h.elements {
        let find = |n: &str| e.props.iter().position(|p| p.name == n);
        let role = match e.name.as_str() {
            "vertex" => {
                let scalar = |n: &str| -> Result<Option<usize>, Fail> {
                    match find(n) {
                        None => Ok(None),
                        Some(i) if matches!(e.props[i].ty, PropType::Scalar(_)) => Ok(Some(i)),
                        Some(_) => Err(header_err(
                            e.line,
                            format!("vertex property `{n}` is a list"),
                        )),
                    }
                };
                let mut xyz = [0; 3];
                for (k, n) in ["x", "y", "z"].iter().enumerate() {
                    xyz[k] = scalar(n)?.ok_or_else(|| {
                        header_err(e.line, format!("the vertex element has no property `{n}`"))
                    })?;
                }
                let normal = match (scalar("nx")?, scalar("ny")?, scalar("nz")?) {
                    (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                    _ => None,
                };
                if e.count >= u32::MAX as u64 {
                    return Err((Location::Line(e.line), ReadErrorKind::TooManyVertices));
                }
                vertex_count = Some(e.count);
                Role::Vertex { xyz, normal }
            }
            "face" => {
                let list = find("vertex_indices")
                    .or_else(|| find("vertex_index"))
                    .ok_or_else(|| {
                        header_err(e.line, "the face element has no list `vertex_indices`")
                    })?;
                match e.props[list].ty {
                    PropType::List { item, .. } if item.is_int() => {}
                    _ => {
                        return Err(header_err(
                            e.line,
                            "`vertex_indices` must be a list of an integer type",
                        ))
                    }
                }
                Role::Face { list }
            }
            _ => Role::Other,
        };
        roles.push(role);
    }
    let nv = vertex_count.ok_or((Location::File, ReadErrorKind::NoVertices))?;
    Ok((roles, nv))
}

/// Checks a face index read as `f64` (exact for every integer type PLY has).
#[inline]
fn face_index(x: f64, nv: u64) -> Result<u32, ReadErrorKind> {
    if x < 0.0 {
        return Err(ReadErrorKind::NegativeIndex(x as i64));
    }
    if x >= nv as f64 {
        return Err(ReadErrorKind::IndexOutOfRange {
            index: x as i64,
            available: nv,
            context: "in the file",
        });
    }
    Ok(x as u32)
}

pub(crate) fn read(bytes: &[u8], b: &mut Builder) -> Result<(), Fail> {
    let mut lines = Lines::new(bytes);
    let header = parse_header(&mut lines)?;
    let (roles, nv) = roles(&header)?;
    match header.encoding {
        Encoding::Ascii => read_ascii(&header, &roles, nv, lines, b),
        enc => read_binary(
            &header,
            &roles,
            nv,
            bytes,
            lines.offset(),
            enc == Encoding::Big,
            b,
        ),
    }
}

fn read_ascii(
    h: &Header,
    roles: &[Role],
    nv: u64,
    mut lines: Lines,
    b: &mut Builder,
) -> Result<(), Fail> {
    let mut vals: Vec<f64> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    for (e, role) in h.elements.iter().zip(roles) {
        // An ASCII record takes at least 2 bytes per property (a digit and a separator).
        let needed = e.count as u128 * 2 * e.props.len().max(1) as u128;
        let remaining = lines.remaining() as u64;
        if needed > remaining as u128 + 1 {
            return Err((
                Location::Line(e.line),
                ReadErrorKind::CountExceedsData {
                    element: e.name.clone(),
                    count: e.count,
                    needed,
                    remaining,
                },
            ));
        }
        match role {
            Role::Vertex { normal, .. } => b.reserve(e.count as usize, 0, normal.is_some()),
            Role::Face { .. } => b.reserve(0, e.count as usize, false),
            Role::Other => b.notes.ignored_elements += e.count as usize,
        }
        vals.clear();
        vals.resize(e.props.len(), 0.0);
        for k in 0..e.count {
            let (ln, s) = loop {
                let Some((ln, raw)) = lines.next() else {
                    return Err((
                        Location::Line(lines.line().max(1)),
                        ReadErrorKind::Truncated(format!(
                            "expected {} {} elements, found {k}",
                            e.count, e.name
                        )),
                    ));
                };
                let s = decode_line(raw).map_err(|k| (Location::Line(ln), k))?;
                if !s.trim().is_empty() {
                    break (ln, s);
                }
            };
            let at = |k| (Location::Line(ln), k);
            let mut tokens = s.split_ascii_whitespace();
            let short = || {
                at(ReadErrorKind::Syntax(format!(
                    "the {} record ends early",
                    e.name
                )))
            };
            for (pi, p) in e.props.iter().enumerate() {
                match p.ty {
                    PropType::Scalar(ty) => {
                        let t = tokens.next().ok_or_else(short)?;
                        let x = parse_f64(t).map_err(at)?;
                        // A `float` property holds an f32, whatever the text's precision: round
                        // so that ASCII and binary files of the same data read the same.
                        vals[pi] = if ty == Scalar::F32 {
                            x as f32 as f64
                        } else {
                            x
                        };
                    }
                    PropType::List { .. } => {
                        let n = parse_count(tokens.next().ok_or_else(short)?).map_err(at)?;
                        let is_faces = matches!(role, Role::Face { list } if *list == pi);
                        if is_faces {
                            idx.clear();
                        }
                        for _ in 0..n {
                            let t = tokens.next().ok_or_else(short)?;
                            if is_faces {
                                let i = parse_i64(t).map_err(at)?;
                                idx.push(face_index(i as f64, nv).map_err(at)?);
                            } else {
                                parse_f64(t).map_err(at)?;
                            }
                        }
                    }
                }
            }
            if tokens.next().is_some() {
                return Err(at(ReadErrorKind::Syntax(format!(
                    "extra values after the {} record",
                    e.name
                ))));
            }
            match role {
                Role::Vertex { xyz, normal } => b
                    .vertex(
                        [vals[xyz[0]], vals[xyz[1]], vals[xyz[2]]],
                        normal.map(|n| [vals[n[0]], vals[n[1]], vals[n[2]]]),
                    )
                    .map_err(at)?,
                Role::Face { .. } => b.polygon(&idx).map_err(at)?,
                Role::Other => {}
            }
        }
    }
    Ok(())
}

/// Reads one binary scalar as `f64` (exact for every PLY integer type).
#[inline(always)]
fn get(data: &[u8], pos: &mut usize, ty: Scalar, big: bool) -> Option<f64> {
    let n = ty.size();
    let bytes = data.get(*pos..*pos + n)?;
    *pos += n;
    macro_rules! num {
        ($t:ty) => {{
            let a: [u8; std::mem::size_of::<$t>()] = bytes.try_into().ok()?;
            if big {
                <$t>::from_be_bytes(a) as f64
            } else {
                <$t>::from_le_bytes(a) as f64
            }
        }};
    }
    Some(match ty {
        Scalar::I8 => bytes[0] as i8 as f64,
        Scalar::U8 => bytes[0] as f64,
        Scalar::I16 => num!(i16),
        Scalar::U16 => num!(u16),
        Scalar::I32 => num!(i32),
        Scalar::U32 => num!(u32),
        Scalar::F32 => num!(f32),
        Scalar::F64 => num!(f64),
    })
}

fn read_binary(
    h: &Header,
    roles: &[Role],
    nv: u64,
    data: &[u8],
    start: usize,
    big: bool,
    b: &mut Builder,
) -> Result<(), Fail> {
    let mut pos = start;
    let mut vals: Vec<f64> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    for (e, role) in h.elements.iter().zip(roles) {
        let needed = e.count as u128 * e.min_binary_size();
        let remaining = (data.len() - pos) as u64;
        if needed > remaining as u128 {
            return Err((
                Location::Line(e.line),
                ReadErrorKind::CountExceedsData {
                    element: e.name.clone(),
                    count: e.count,
                    needed,
                    remaining,
                },
            ));
        }
        // With an empty record size the count is unbounded by the data: reserve nothing then.
        let cap = if e.min_binary_size() == 0 {
            0
        } else {
            e.count as usize
        };
        match role {
            Role::Vertex { normal, .. } => b.reserve(cap, 0, normal.is_some()),
            Role::Face { .. } => b.reserve(0, cap, false),
            Role::Other => b.notes.ignored_elements += e.count as usize,
        }
        if e.min_binary_size() == 0 && e.count > 0 {
            return Err(header_err(
                e.line,
                format!("element `{}` has no properties", e.name),
            ));
        }
        vals.clear();
        vals.resize(e.props.len(), 0.0);
        for k in 0..e.count {
            let rec = pos;
            let at = |kind| {
                (
                    Location::Element {
                        element: e.name.clone(),
                        index: k,
                        byte: rec as u64,
                    },
                    kind,
                )
            };
            let short = || {
                at(ReadErrorKind::Truncated(format!(
                    "the {} record is cut short",
                    e.name
                )))
            };
            for (pi, p) in e.props.iter().enumerate() {
                match p.ty {
                    PropType::Scalar(s) => {
                        vals[pi] = get(data, &mut pos, s, big).ok_or_else(short)?;
                    }
                    PropType::List { count, item } => {
                        let n = get(data, &mut pos, count, big).ok_or_else(short)?;
                        if n < 0.0 {
                            return Err(at(ReadErrorKind::Syntax(format!(
                                "negative list length {n}"
                            ))));
                        }
                        let n = n as usize;
                        if (data.len() - pos) / item.size() < n {
                            return Err(short());
                        }
                        if matches!(role, Role::Face { list } if *list == pi) {
                            idx.clear();
                            for _ in 0..n {
                                let x = get(data, &mut pos, item, big).ok_or_else(short)?;
                                idx.push(face_index(x, nv).map_err(at)?);
                            }
                        } else {
                            pos += n * item.size();
                        }
                    }
                }
            }
            match role {
                Role::Vertex { xyz, normal } => b
                    .vertex(
                        [vals[xyz[0]], vals[xyz[1]], vals[xyz[2]]],
                        normal.map(|n| [vals[n[0]], vals[n[1]], vals[n[2]]]),
                    )
                    .map_err(at)?,
                Role::Face { .. } => b.polygon(&idx).map_err(at)?,
                Role::Other => {}
            }
        }
    }
    Ok(())
}
