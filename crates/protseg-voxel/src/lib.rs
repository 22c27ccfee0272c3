//! Voxel and point-set I/O for protseg.
//!
//! This crate is the door between files and the numerical crates: it reads and writes the
//! frames, labels and fixture sequences described in docs/outputs.md and docs/usage.md, and owns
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
    /// The operating system refused a read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The operating system refused a write (a full disk, a folder that cannot be written):
    /// a failure of the machine, not of the input.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file or folder concerned.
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

    /// A failed write to `path`.
    pub fn write(path: &Path, source: std::io::Error) -> Self {
        Error::Write {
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
    // A failed write (a full disk) leaves neither the final file nor the temporary one.
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            Error::write(path, e)
        })
}

/// Whether `name` is a temporary file of [`write_atomic`] (`.NAME.PID.tmp`), which a process
/// killed between its write and its rename leaves behind.
pub fn is_atomic_leftover(name: &str) -> bool {
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
        return false;
    };
    inner.rsplit_once('.').is_some_and(|(file, pid)| {
        !file.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
    })
}

/// The 64-bit FNV-1a hash of bytes that follow those already hashed into `hash` (start from
/// [`FNV1A_START`]). FNV-1a is fixed by its definition, unlike the standard library's hasher,
/// which may change between releases; telling one file from another needs no cryptography.
pub fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The FNV-1a hash of no bytes: where [`fnv1a`] starts.
pub const FNV1A_START: u64 = 0xcbf2_9ce4_8422_2325;

/// A file's size and the FNV-1a hash of its bytes ([`fnv1a`]), to tell whether a file is the
/// one a run read before.
pub fn fingerprint(path: &Path) -> Result<(u64, u64), Error> {
    use std::io::Read;
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hash = FNV1A_START;
    let mut size = 0u64;
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buffer).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            return Ok((size, hash));
        }
        size += n as u64;
        hash = fnv1a(hash, &buffer[..n]);
    }
}

/// Reads a whole file, naming it in the error.
pub fn read_file(path: &Path) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprint_is_fnv1a_of_the_bytes() {
        // The published FNV-1a 64-bit test vectors: "" and "a" and "foobar".
        let dir = std::env::temp_dir().join(format!("protseg-fnv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (text, hash) in [
            ("", 0xcbf2_9ce4_8422_2325u64),
            ("a", 0xaf63_dc4c_8601_ec8c),
            ("foobar", 0x8594_4171_f739_67e8),
        ] {
            let path = dir.join("file");
            std::fs::write(&path, text).unwrap();
            assert_eq!(fingerprint(&path).unwrap(), (text.len() as u64, hash));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn leftovers_are_told_from_other_files() {
        assert!(is_atomic_leftover(".0007.npy.4242.tmp"));
        assert!(is_atomic_leftover(".summary.json.1.tmp"));
        for other in [
            "0007.npy",
            ".0007.npy.tmp",
            ".x.12a.tmp",
            "..1.tmp",
            ".a.1.tmp.bak",
        ] {
            assert!(!is_atomic_leftover(other), "{other}");
        }
    }

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("protseg-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The target is a directory, so the rename fails after the write succeeded.
        let target = dir.join("taken");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        assert!(write_atomic(&target, b"bytes").is_err());
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("taken")]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
