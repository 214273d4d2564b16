//! [`MeshError`]: what went wrong with which mesh file, where, and what was expected.
//!
//! A parse error names the file, the place — a line for text files and text headers, a byte
//! offset for binary data — and, in its message, the element ("vertex 17", "face 3") and
//! what was expected. Displayed like the point-file errors: `a.obj:12: face 3: …`,
//! `b.ply: byte 1040: face 2: …`.

use std::fmt;

/// Where in a file a problem is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line of a text file (or of a binary file's text header).
    Line(usize),
    /// A 0-based byte offset into a binary file.
    Byte(u64),
    /// The file as a whole (a count that does not add up, a missing element).
    File,
}

/// A bad mesh file, or a mesh that cannot be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Read { file: String, message: String },
    /// The file could not be written.
    #[error("{file}: cannot write: {message}")]
    Write { file: String, message: String },
    /// The file name's extension is not a mesh format.
    #[error("{file}: unknown mesh extension; expected .obj, .ply, .stl, .off, .gltf or .glb")]
    UnknownFormat { file: String },
    /// Malformed content.
    #[error("{}", ParseDisplay(file, at, message))]
    Parse {
        file: String,
        at: Location,
        message: String,
    },
    /// A mesh that breaks the [`Mesh::validate`](super::Mesh::validate) invariants (or a
    /// generator's parameters out of range).
    #[error("invalid mesh: {0}")]
    Invalid(String),
}

struct ParseDisplay<'a>(&'a String, &'a Location, &'a String);

impl fmt::Display for ParseDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ParseDisplay(file, at, message) = self;
        match at {
            Location::Line(line) => write!(f, "{file}:{line}: {message}"),
            Location::Byte(byte) => write!(f, "{file}: byte {byte}: {message}"),
            Location::File => write!(f, "{file}: {message}"),
        }
    }
}

/// A parse failure before the file name is attached.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Failure {
    pub at: Location,
    pub message: String,
}

impl Failure {
    pub fn line(line: usize, message: impl Into<String>) -> Self {
        Failure {
            at: Location::Line(line),
            message: message.into(),
        }
    }
    pub fn byte(byte: usize, message: impl Into<String>) -> Self {
        Failure {
            at: Location::Byte(byte as u64),
            message: message.into(),
        }
    }
    pub fn file(message: impl Into<String>) -> Self {
        Failure {
            at: Location::File,
            message: message.into(),
        }
    }
    pub fn in_file(self, file: &str) -> MeshError {
        MeshError::Parse {
            file: file.to_string(),
            at: self.at,
            message: self.message,
        }
    }
}

pub(crate) type Parsed<T> = Result<T, Failure>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_and_place() {
        assert_eq!(
            Failure::line(12, "face 3: bad")
                .in_file("a.obj")
                .to_string(),
            "a.obj:12: face 3: bad"
        );
        assert_eq!(
            Failure::byte(1040, "face 2: bad")
                .in_file("b.ply")
                .to_string(),
            "b.ply: byte 1040: face 2: bad"
        );
        assert_eq!(
            Failure::file("no faces").in_file("c.off").to_string(),
            "c.off: no faces"
        );
    }
}
