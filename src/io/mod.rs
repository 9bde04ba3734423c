//! Reading meshes and point clouds, writing curvature.
//!
//! # Reading
//! [`load`] reads OBJ, PLY (ASCII, binary little and big endian), OFF and XYZ files. The format
//! follows the extension and is checked against the content (a `.obj` file that starts like a
//! PLY file is an error, not a guess). The result is a [`Loaded`]: a [`Shape`] (a triangle mesh,
//! or a point cloud when the file has vertices but no faces), notes on what loading changed, and
//! the format.
//!
//! **Numbering.** Row `i` of the output is the file's `i`-th vertex, always: unreferenced
//! vertices stay; OBJ vertices shared between groups or objects stay one vertex; OBJ `l` and `p`
//! statements are not faces (they are counted in [`LoadNotes::ignored_elements`]). The only
//! exception is the opt-in [`LoadOptions::drop_non_finite`], which removes vertices and reports
//! the survivors' file indices in [`LoadNotes::kept_vertices`].
//!
//! **Polygons** with more than three vertices are fan-triangulated, `(v0, v[i], v[i+1])` for
//! `i = 1..n-1`, preserving the winding, and counted in [`LoadNotes::polygons`].
//!
//! **Readers are this crate's own.** tobj (the usual OBJ crate) renumbers vertices by first use
//! within each model, splits vertices shared across groups and drops unreferenced ones; none of
//! its `LoadOptions` keeps the file's numbering (its `add_vertex` always goes through a per-model
//! index map), so the OBJ reader is written here. The PLY reader is too: ply-rs-bw is safe
//! against huge header counts, but its ready-made element type is a hash map per record (too
//! heavy for a million faces) and its errors carry a line number but no element index for binary
//! bodies. All readers work on the whole file in memory (its size bounds the memory used), never
//! reserve from a header count more than the remaining bytes can hold, and return a
//! [`ReadError`] naming the file, the line (or binary element and byte) and the problem.
//!
//! # Writing
//! [`write_csv`] writes the CSV contract of DESIGN.md §2 and [`write_ply`] a PLY file with the
//! per-vertex values as float properties and colours from [`colormap`].

// A `ReadError` (path, location, kind) is about 128 bytes; it is returned once per failed read,
// never in a hot loop, so it is not boxed here (the crate-wide `Error` boxes it).
#![allow(clippy::result_large_err)]

pub mod colormap;
mod csv;
mod csv_read;
mod error;
mod obj;
mod off;
mod ply;
mod ply_write;
mod text;
mod xyz;

pub use csv::{write_csv, write_csv_path};
pub use csv_read::{read_csv_path, read_csv_str, CsvTable};
pub use error::{Location, ReadError, ReadErrorKind, WriteError};
pub use ply_write::{write_ply, write_ply_path, PlyEncoding, PlyGeometry};

use crate::geometry::{Point3, PointCloud, TriMesh, Vec3};
use std::fmt;
use std::path::Path;

/// A supported input format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (`v` and `f` statements).
    Obj,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// Object File Format (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`...).
    Off,
    /// One point per line: `x y z` or `x y z nx ny nz`.
    Xyz,
}

impl Format {
    /// The format named by a path's extension (case-insensitive), if any.
    ///
    /// ```
    /// use curvest::io::Format;
    /// assert_eq!(Format::from_path("a/bunny.PLY".as_ref()), Some(Format::Ply));
    /// assert_eq!(Format::from_path("notes.txt".as_ref()), None);
    /// ```
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            "off" => Some(Format::Off),
            "xyz" => Some(Format::Xyz),
            _ => None,
        }
    }

    /// The format's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Off => "OFF",
            Format::Xyz => "XYZ",
        }
    }
}

/// Options for [`load`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Drop vertices with a NaN or infinite coordinate (or normal component) and every face
    /// that uses one, instead of failing. Off by default: a non-finite coordinate is an error.
    pub drop_non_finite: bool,
}

impl LoadOptions {
    /// Sets [`LoadOptions::drop_non_finite`].
    pub fn with_drop_non_finite(mut self, drop: bool) -> Self {
        self.drop_non_finite = drop;
        self
    }
}

/// What loading did to the file's content, for the user to know.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadNotes {
    /// Faces with more than three vertices that were fan-triangulated.
    pub polygons: usize,
    /// Triangles those polygons became.
    pub polygon_triangles: usize,
    /// Vertices dropped because of a non-finite value ([`LoadOptions::drop_non_finite`]).
    pub dropped_vertices: usize,
    /// Triangles dropped because they used a dropped vertex.
    pub dropped_faces: usize,
    /// Records that are neither vertices nor faces and were skipped: OBJ `l` and `p`
    /// statements, PLY elements other than `vertex` and `face`.
    pub ignored_elements: usize,
    /// When vertices were dropped: the file index (0-based) of each output row. `None` when
    /// output row `i` is the file's vertex `i`.
    pub kept_vertices: Option<Vec<u32>>,
}

impl fmt::Display for LoadNotes {
    /// One line per note that applies; nothing when loading changed nothing.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.polygons > 0 {
            writeln!(
                f,
                "note: {} polygons triangulated into {} triangles",
                self.polygons, self.polygon_triangles
            )?;
        }
        if self.dropped_vertices > 0 {
            writeln!(
                f,
                "note: dropped {} vertices with non-finite values and {} faces using them",
                self.dropped_vertices, self.dropped_faces
            )?;
        }
        if self.ignored_elements > 0 {
            writeln!(
                f,
                "note: ignored {} records that are neither vertices nor faces",
                self.ignored_elements
            )?;
        }
        Ok(())
    }
}

/// The geometry a file holds.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A triangle mesh (the file had at least one face).
    Mesh(TriMesh),
    /// A point cloud (vertices but no faces); normals kept when the file has them.
    Cloud(PointCloud),
}

impl Shape {
    /// Number of vertices or points.
    pub fn vertex_count(&self) -> usize {
        match self {
            Shape::Mesh(m) => m.vertex_count(),
            Shape::Cloud(c) => c.len(),
        }
    }

    /// The positions.
    pub fn positions(&self) -> &[Point3] {
        match self {
            Shape::Mesh(m) => &m.positions,
            Shape::Cloud(c) => &c.positions,
        }
    }
}

/// The result of [`load`].
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The mesh or cloud.
    pub shape: Shape,
    /// Per-vertex normals read from a mesh file (PLY `nx ny nz`, NOFF); clouds carry theirs in
    /// [`PointCloud::normals`].
    pub mesh_normals: Option<Vec<Vec3>>,
    /// What loading changed.
    pub notes: LoadNotes,
    /// The format read.
    pub format: Format,
}

/// Reads a mesh or point cloud, choosing the format by the extension and checking it against
/// the content.
///
/// ```no_run
/// use curvest::io::{load, LoadOptions, Shape};
/// let loaded = load("bunny.ply", &LoadOptions::default())?;
/// if let Shape::Mesh(mesh) = &loaded.shape {
///     println!("{} vertices, {} faces", mesh.vertex_count(), mesh.face_count());
/// }
/// print!("{}", loaded.notes);
/// # Ok::<(), curvest::io::ReadError>(())
/// ```
pub fn load(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Loaded, ReadError> {
    let path = path.as_ref();
    let format = Format::from_path(path).ok_or_else(|| {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        ReadError::new(path, Location::File, ReadErrorKind::UnknownFormat(ext))
    })?;
    let bytes = std::fs::read(path).map_err(|e| ReadError::new(path, Location::File, e.into()))?;
    load_bytes(&bytes, format, path, options)
}

/// Reads `bytes` as `format`; `path` is only used in error messages. See [`load`].
///
/// ```
/// use curvest::io::{load_bytes, Format, LoadOptions, Shape};
/// let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n";
/// let l = load_bytes(obj, Format::Obj, "quad.obj".as_ref(), &LoadOptions::default()).unwrap();
/// let Shape::Mesh(m) = l.shape else { panic!() };
/// assert_eq!(m.triangles, vec![[0, 1, 3], [0, 3, 2]]);
/// assert_eq!(l.notes.polygons, 1);
/// ```
pub fn load_bytes(
    bytes: &[u8],
    format: Format,
    path: &Path,
    options: &LoadOptions,
) -> Result<Loaded, ReadError> {
    let err = |(location, kind)| ReadError::new(path, location, kind);
    if bytes.is_empty() {
        return Err(err((Location::File, ReadErrorKind::Empty)));
    }
    if let Some(found) = sniff(bytes) {
        if found != format {
            return Err(err((
                Location::File,
                ReadErrorKind::FormatMismatch {
                    expected: format.name(),
                    found: format!("looks like {}", found.name()),
                },
            )));
        }
    }
    let mut b = Builder::new(options);
    match format {
        Format::Obj => obj::read(bytes, &mut b),
        Format::Ply => ply::read(bytes, &mut b),
        Format::Off => off::read(bytes, &mut b),
        Format::Xyz => xyz::read(bytes, &mut b),
    }
    .map_err(err)?;
    b.finish(format).map_err(err)
}

/// Guesses a format from the first significant line (first 4 KiB only); `None` when the
/// content does not say (for example bare numbers, which both XYZ and headerless OFF use).
fn sniff(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
        return Some(Format::Ply);
    }
    let head = &bytes[..bytes.len().min(4096)];
    let head = head.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(head);
    for (_, line) in text::Lines::new(head) {
        let Ok(s) = text::decode_line(line) else {
            return None;
        };
        let Some(tok) = s.split_ascii_whitespace().next() else {
            continue;
        };
        if tok.ends_with("OFF") && tok.len() <= 6 {
            return Some(Format::Off);
        }
        return match tok {
            "v" | "vn" | "vt" | "f" | "o" | "g" | "mtllib" | "usemtl" | "s" => Some(Format::Obj),
            _ => None,
        };
    }
    None
}

/// Accumulates what a reader finds, applies the options, and builds the [`Loaded`].
pub(crate) struct Builder<'o> {
    options: &'o LoadOptions,
    pub(crate) positions: Vec<Point3>,
    pub(crate) normals: Option<Vec<Vec3>>,
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Indices of vertices with non-finite values (only when dropping them).
    bad: Vec<u32>,
    pub(crate) notes: LoadNotes,
}

impl<'o> Builder<'o> {
    fn new(options: &'o LoadOptions) -> Self {
        Self {
            options,
            positions: Vec::new(),
            normals: None,
            triangles: Vec::new(),
            bad: Vec::new(),
            notes: LoadNotes::default(),
        }
    }

    /// Reserves room for `vertices` and `triangles` more; callers pass counts already bounded
    /// by the bytes remaining in the file.
    pub(crate) fn reserve(&mut self, vertices: usize, triangles: usize, normals: bool) {
        self.positions.reserve(vertices);
        self.triangles.reserve(triangles);
        if normals {
            self.normals.get_or_insert_with(Vec::new).reserve(vertices);
        }
    }

    /// Number of vertices so far.
    pub(crate) fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Adds a vertex (and its normal, when the file has normals: then every vertex must have
    /// one). A non-finite value is an error unless the options say to drop such vertices.
    pub(crate) fn vertex(&mut self, p: [f64; 3], n: Option<[f64; 3]>) -> Result<(), ReadErrorKind> {
        if self.positions.len() >= u32::MAX as usize - 1 {
            return Err(ReadErrorKind::TooManyVertices);
        }
        let bad = p.iter().chain(n.iter().flatten()).find(|x| !x.is_finite());
        if let Some(x) = bad {
            if !self.options.drop_non_finite {
                return Err(ReadErrorKind::NonFinite(format!("{x}")));
            }
            self.bad.push(self.positions.len() as u32);
        }
        self.positions.push(Point3::new(p[0], p[1], p[2]));
        if let Some(n) = n {
            self.normals
                .get_or_insert_with(Vec::new)
                .push(Vec3::new(n[0], n[1], n[2]));
        }
        Ok(())
    }

    /// Adds a face given by vertex indices (already checked to be in range), fan-triangulating
    /// polygons.
    pub(crate) fn polygon(&mut self, idx: &[u32]) -> Result<(), ReadErrorKind> {
        if idx.len() < 3 {
            return Err(ReadErrorKind::FaceTooSmall(idx.len() as u64));
        }
        for i in 1..idx.len() - 1 {
            self.triangles.push([idx[0], idx[i], idx[i + 1]]);
        }
        if idx.len() > 3 {
            self.notes.polygons += 1;
            self.notes.polygon_triangles += idx.len() - 2;
        }
        Ok(())
    }

    fn finish(mut self, format: Format) -> Result<Loaded, (Location, ReadErrorKind)> {
        if self.positions.is_empty() {
            return Err((Location::File, ReadErrorKind::NoVertices));
        }
        if !self.bad.is_empty() {
            let n = self.positions.len();
            let mut new_index = vec![u32::MAX; n];
            let mut kept = Vec::with_capacity(n - self.bad.len());
            let mut bad = self.bad.iter().peekable();
            for (i, slot) in new_index.iter_mut().enumerate() {
                if bad.peek() == Some(&&(i as u32)) {
                    bad.next();
                } else {
                    *slot = kept.len() as u32;
                    kept.push(i as u32);
                }
            }
            let before = self.triangles.len();
            self.triangles.retain_mut(|t| {
                for v in t.iter_mut() {
                    *v = new_index[*v as usize];
                }
                t.iter().all(|&v| v != u32::MAX)
            });
            self.positions = kept.iter().map(|&i| self.positions[i as usize]).collect();
            if let Some(normals) = &mut self.normals {
                *normals = kept.iter().map(|&i| normals[i as usize]).collect();
            }
            self.notes.dropped_vertices = self.bad.len();
            self.notes.dropped_faces = before - self.triangles.len();
            self.notes.kept_vertices = Some(kept);
            if self.positions.is_empty() {
                return Err((Location::File, ReadErrorKind::NoVertices));
            }
        }
        let (shape, mesh_normals) = if self.triangles.is_empty() && self.notes.dropped_faces == 0 {
            (
                Shape::Cloud(PointCloud {
                    positions: self.positions,
                    normals: self.normals,
                }),
                None,
            )
        } else {
            (
                Shape::Mesh(TriMesh {
                    positions: self.positions,
                    triangles: self.triangles,
                }),
                self.normals,
            )
        };
        Ok(Loaded {
            shape,
            mesh_normals,
            notes: self.notes,
            format,
        })
    }
}
