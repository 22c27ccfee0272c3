//! Voxel and point-set I/O for protseg.
//!
//! This crate is the door between files and the numerical crates: it reads and writes the
//! frames, labels and fixture sequences described in the project's file contracts, and owns
//! the label palette so that every writer colours a cluster id the same way.
//!
//! What it holds today:
//!
//! - [`npy`]: NumPy `.npy` arrays of `int32` (voxel coordinates `(N, 3)` and labels `(N,)`).
//! - [`fixture`]: synthetic fixture sequences (`manifest.json`, `frames/`, `truth/`).
//! - [`palette`]: the fixed label colours.
//! - [`write_atomic`]: every file is written under a temporary name and renamed, so an
//!   interrupted run never leaves a file that looks complete.
//!
//! ```
//! use protseg_voxel::npy;
//! let points = vec![[0, 0, 0], [1, 2, 3]];
//! let bytes = npy::encode_i32(&[points.len(), 3], points.as_flattened());
//! let array = npy::decode_i32(&bytes).unwrap();
//! assert_eq!(array.shape, vec![2, 3]);
//! assert_eq!(array.data, vec![0, 0, 0, 1, 2, 3]);
//! ```

pub mod binvox;
pub mod fixture;
pub mod frame;
pub mod mesh;
pub mod npy;
pub mod obj;
pub mod off;
pub mod palette;
pub mod ply;
pub mod sequence;
pub mod ssd;
pub mod text;
pub mod write;

use std::path::{Path, PathBuf};

/// An integer voxel coordinate: the index of a cell of a regular grid.
pub type GridPoint = [i32; 3];

/// Everything that can go wrong while reading or writing voxel data.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused a read or a write.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The bytes of a file do not follow its format.
    #[error("{}: byte {offset}: {message}", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
        /// Where in the file the problem was found.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// A line of a text file does not follow its format.
    #[error("{}: line {line}: {message}", path.display())]
    Line {
        /// The file concerned.
        path: PathBuf,
        /// The line number, from 1.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The file is well formed but its content is not what was asked for.
    #[error("{}: {message}", path.display())]
    Content {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A file whose content is not what it must be.
    pub fn content(path: &Path, message: impl Into<String>) -> Self {
        Error::Content {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

/// Where in a file a parse error was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// A byte offset from the start of the file.
    Byte(u64),
    /// A line number, from 1.
    Line(u64),
}

/// A parse error of file contents, before the file's name is known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// Where.
    pub at: Location,
    /// What is wrong.
    pub message: String,
}

impl ParseError {
    /// An error at a byte offset.
    pub fn byte(offset: usize, message: impl Into<String>) -> Self {
        ParseError {
            at: Location::Byte(offset as u64),
            message: message.into(),
        }
    }

    /// An error on a line (counted from 1).
    pub fn line(line: usize, message: impl Into<String>) -> Self {
        ParseError {
            at: Location::Line(line as u64),
            message: message.into(),
        }
    }

    /// The error, naming the file it was found in.
    pub fn in_file(self, path: &Path) -> Error {
        match self.at {
            Location::Byte(offset) => Error::Format {
                path: path.to_path_buf(),
                offset,
                message: self.message,
            },
            Location::Line(line) => Error::Line {
                path: path.to_path_buf(),
                line,
                message: self.message,
            },
        }
    }
}

impl From<npy::DecodeError> for ParseError {
    fn from(e: npy::DecodeError) -> Self {
        ParseError {
            at: Location::Byte(e.offset),
            message: e.message,
        }
    }
}

/// The bytes as UTF-8 text, or an error on the line of the first invalid byte.
pub(crate) fn text_of(bytes: &[u8]) -> Result<&str, ParseError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        ParseError::line(line, "not UTF-8 text")
    })
}

/// Parses a number, refusing NaN and infinities.
pub(crate) fn finite(token: &str, what: &str) -> Result<f64, String> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{what} '{token}' is not a finite number")),
        Err(_) => Err(format!("{what} '{token}' is not a number")),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename,
/// so that readers never see a half-written file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::content(path, "not a file path"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Reads a whole file, naming it in the error.
pub fn read_file(path: &Path) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}
