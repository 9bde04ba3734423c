//! The reader's and writers' error types: every read error names the file, where in it the
//! problem is (a line, an element of a binary PLY, or a byte offset), and what the problem is.

use std::fmt;
use std::path::PathBuf;

/// Where in a file a read error was found.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Location {
    /// The file as a whole (empty file, unknown extension, I/O failure).
    File,
    /// A 1-based line of a text file (or of a PLY header or ASCII PLY body).
    Line(usize),
    /// Record `index` (0-based) of element `element` in a binary PLY body, starting at byte
    /// offset `byte` of the file.
    Element {
        /// The element's name as declared in the header (`vertex`, `face`, ...).
        element: String,
        /// 0-based index of the record within the element.
        index: u64,
        /// Byte offset of the record in the file.
        byte: u64,
    },
    /// A 0-based byte offset.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => Ok(()),
            Location::Line(n) => write!(f, "line {n}"),
            Location::Element {
                element,
                index,
                byte,
            } => write!(f, "{element} {index} (byte {byte})"),
            Location::Byte(b) => write!(f, "byte {b}"),
        }
    }
}

/// What went wrong while reading a file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadErrorKind {
    /// The operating system could not read the file.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The file has no bytes.
    #[error("the file is empty")]
    Empty,
    /// The file has no vertex (only comments, blank lines, or zero counts).
    #[error("the file contains no vertices")]
    NoVertices,
    /// The extension names no supported format.
    #[error("unknown extension `{0}` (expected .obj, .ply, .off or .xyz)")]
    UnknownFormat(String),
    /// The content does not look like the format the extension names.
    #[error("the extension says {expected} but the content {found}")]
    FormatMismatch {
        /// The format named by the extension.
        expected: &'static str,
        /// What the content looks like instead.
        found: String,
    },
    /// The text is UTF-16 (byte-order mark), which no supported format uses.
    #[error("the text is UTF-16; re-save it as UTF-8 or ASCII")]
    Utf16,
    /// A NUL byte in a text format (binary data, or UTF-16 without a byte-order mark).
    #[error("NUL byte in text: the file is binary or UTF-16")]
    NulByte,
    /// A line of a text format is not valid UTF-8.
    #[error("the line is not valid UTF-8")]
    NotUtf8,
    /// A PLY header is malformed or declares something unsupported.
    #[error("bad header: {0}")]
    BadHeader(String),
    /// A line or record does not have the expected shape.
    #[error("{0}")]
    Syntax(String),
    /// A token that should be a number is not one.
    #[error("malformed number `{0}`")]
    MalformedNumber(String),
    /// A coordinate (or normal component) is NaN or infinite. Use the drop-non-finite option
    /// to skip such vertices and the faces that use them.
    #[error(
        "non-finite value `{0}` (NaN or infinity); pass --drop-non-finite to skip such vertices"
    )]
    NonFinite(String),
    /// A header count needs more data than the file holds.
    #[error("the header declares {count} {element} elements, needing at least {needed} bytes, but only {remaining} bytes follow")]
    CountExceedsData {
        /// The element's name.
        element: String,
        /// The declared count.
        count: u64,
        /// The least number of bytes that many elements occupy.
        needed: u128,
        /// The bytes left in the file.
        remaining: u64,
    },
    /// The file ends before the data its header (or the current record) announced.
    #[error("unexpected end of file: {0}")]
    Truncated(String),
    /// OBJ face index 0 (OBJ indices start at 1).
    #[error(
        "vertex index 0 (OBJ indices start at 1; negative ones count back from the last vertex)"
    )]
    IndexZero,
    /// A face refers to a vertex that does not exist.
    #[error("vertex index {index} is out of range: {available} vertices {context}")]
    IndexOutOfRange {
        /// The index as written in the file.
        index: i64,
        /// The number of vertices it was checked against.
        available: u64,
        /// "in the file", "read so far", ...
        context: &'static str,
    },
    /// A negative index where the format has none (PLY, OFF).
    #[error("negative vertex index {0}")]
    NegativeIndex(i64),
    /// A face with fewer than three vertices.
    #[error("a face needs at least 3 vertices, this one has {0}")]
    FaceTooSmall(u64),
    /// More vertices than a `u32` index can address.
    #[error("more than {} vertices", u32::MAX - 1)]
    TooManyVertices,
}

/// A failure to read a mesh or point cloud file: the file, the place, the problem.
///
/// Its message reads `PATH: LOCATION: PROBLEM`, for example
/// `bunny.obj: line 12: vertex index 0 (OBJ indices start at 1; ...)`.
#[derive(Debug, thiserror::Error)]
#[error("{}{}{}: {kind}", path.display(), if matches!(location, Location::File) { "" } else { ": " }, location)]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// Where in it.
    pub location: Location,
    /// What went wrong (part of the message, so not also reported as a `source`).
    pub kind: ReadErrorKind,
}

impl ReadError {
    /// A new error.
    pub fn new(path: impl Into<PathBuf>, location: Location, kind: ReadErrorKind) -> Self {
        Self {
            path: path.into(),
            location,
            kind,
        }
    }
}

/// A failure to write an output file.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot write: {error}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// The underlying failure (part of the message).
    pub error: std::io::Error,
}

/// Shortens a token for an error message (a 10 MB garbage line must not become a 10 MB message).
pub(crate) fn clip(token: &str) -> String {
    const MAX: usize = 40;
    if token.len() <= MAX {
        return token.to_string();
    }
    let mut end = MAX;
    while !token.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}... ({} bytes)", &token[..end], token.len())
}
