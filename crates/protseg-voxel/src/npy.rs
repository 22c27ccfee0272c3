//! NumPy `.npy` arrays of little-endian `int32`, format versions 1.0 to 3.0.
//!
//! The writer produces exactly what `numpy.save` writes for a C-ordered `<i4` array (version
//! 1.0, header padded with spaces to a multiple of 64 bytes and ended by a newline), so that
//! the output is byte-identical to NumPy's. The reader accepts any header NumPy writes for
//! such an array, and checks the declared shape against the bytes actually present before it
//! allocates anything.

use crate::Error;
use std::path::Path;

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// A decoded array: its shape and its elements in C (row-major) order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayI32 {
    /// The dimensions, outermost first.
    pub shape: Vec<usize>,
    /// The elements in row-major order; `data.len()` is the product of `shape`.
    pub data: Vec<i32>,
}

/// A problem found in the bytes of an array, at a byte offset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError {
    /// Where the problem was found.
    pub offset: u64,
    /// What is wrong.
    pub message: String,
}

fn fail<T>(offset: usize, message: impl Into<String>) -> Result<T, DecodeError> {
    Err(DecodeError {
        offset: offset as u64,
        message: message.into(),
    })
}

/// Encodes a C-ordered `int32` array of the given shape, as `numpy.save` would.
///
/// # Panics
/// If `data.len()` is not the product of `shape` (a programming error of the caller).
pub fn encode_i32(shape: &[usize], data: &[i32]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "array shape and data length disagree"
    );
    let shape_text = match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    };
    let mut header = format!("{{'descr': '<i4', 'fortran_order': False, 'shape': {shape_text}, }}");
    // NumPy pads so that magic (6) + version (2) + length (2) + header is a multiple of 64.
    let unpadded = MAGIC.len() + 4 + header.len() + 1;
    header.extend(std::iter::repeat_n(' ', (64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * data.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Decodes an `int32` array written by NumPy (C order, little-endian).
pub fn decode_i32(bytes: &[u8]) -> Result<ArrayI32, DecodeError> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return fail(0, "not a NumPy .npy file (bad magic)");
    }
    let (header_len, header_start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return fail(8, "truncated header length");
            }
            let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (len as usize, 12)
        }
        v => return fail(6, format!("unsupported .npy format version {v}")),
    };
    let data_start = header_start + header_len;
    if bytes.len() < data_start {
        return fail(header_start, "header is longer than the file");
    }
    let header = std::str::from_utf8(&bytes[header_start..data_start])
        .or_else(|_| fail(header_start, "header is not text"))?;
    let descr = dict_value(header, "descr").ok_or(DecodeError {
        offset: header_start as u64,
        message: "header has no 'descr'".into(),
    })?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    if descr != "<i4" && descr != "|i4" {
        return fail(
            header_start,
            format!("expected int32 ('<i4') elements, found '{descr}'"),
        );
    }
    let shape = parse_shape(header, header_start)?;
    let fortran = dict_value(header, "fortran_order").map(str::trim) == Some("True");
    if fortran && shape.len() > 1 {
        return fail(
            header_start,
            "Fortran-ordered arrays are not supported here",
        );
    }
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or(DecodeError {
            offset: header_start as u64,
            message: "declared shape overflows".into(),
        })?;
    let available = (bytes.len() - data_start) / 4;
    if count > available {
        return fail(
            data_start,
            format!("header declares {count} elements but the file holds {available}"),
        );
    }
    if count < available || !(bytes.len() - data_start).is_multiple_of(4) {
        return fail(
            data_start + 4 * count,
            "trailing bytes after the declared elements",
        );
    }
    let data = bytes[data_start..]
        .chunks_exact(4)
        .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok(ArrayI32 { shape, data })
}

/// The text of the value of `key` in a NumPy header dictionary, up to the next top-level comma.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let pattern_single = format!("'{key}'");
    let pattern_double = format!("\"{key}\"");
    let at = header
        .find(&pattern_single)
        .or_else(|| header.find(&pattern_double))?;
    let rest = &header[at + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0;
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

fn parse_shape(header: &str, offset: usize) -> Result<Vec<usize>, DecodeError> {
    let text = dict_value(header, "shape").ok_or(DecodeError {
        offset: offset as u64,
        message: "header has no 'shape'".into(),
    })?;
    let inner = text
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or(DecodeError {
            offset: offset as u64,
            message: format!("shape '{text}' is not a tuple"),
        })?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>().map_err(|_| DecodeError {
                offset: offset as u64,
                message: format!("shape entry '{s}' is not a size"),
            })
        })
        .collect()
}

/// Writes `(N, 3)` voxel coordinates to `path` (atomically).
pub fn write_points(path: &Path, points: &[[i32; 3]]) -> Result<(), Error> {
    crate::write_atomic(path, &encode_i32(&[points.len(), 3], points.as_flattened()))
}

/// Writes one `int32` label per point to `path` (atomically).
pub fn write_labels(path: &Path, labels: &[i32]) -> Result<(), Error> {
    crate::write_atomic(path, &encode_i32(&[labels.len()], labels))
}

fn read_array(path: &Path) -> Result<ArrayI32, Error> {
    let bytes = crate::read_file(path)?;
    decode_i32(&bytes).map_err(|e| Error::Format {
        path: path.to_path_buf(),
        offset: e.offset,
        message: e.message,
    })
}

/// Reads `(N, 3)` int32 voxel coordinates.
pub fn read_points(path: &Path) -> Result<Vec<[i32; 3]>, Error> {
    let array = read_array(path)?;
    if array.shape.len() != 2 || array.shape[1] != 3 {
        return Err(Error::content(
            path,
            format!("expected an (N, 3) array, found shape {:?}", array.shape),
        ));
    }
    Ok(array
        .data
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}

/// Reads a one-dimensional int32 label array.
pub fn read_labels(path: &Path) -> Result<Vec<i32>, Error> {
    let array = read_array(path)?;
    if array.shape.len() != 1 {
        return Err(Error::content(
            path,
            format!(
                "expected a one-dimensional array, found shape {:?}",
                array.shape
            ),
        ));
    }
    Ok(array.data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_numpy_layout() {
        // numpy.save(np.zeros((2, 3), dtype='<i4')) writes this exact 128-byte header.
        let bytes = encode_i32(&[2, 3], &[0; 6]);
        assert_eq!((bytes.len() - 24) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..bytes.len() - 24]).unwrap();
        assert!(header.starts_with("{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(header.ends_with('\n'));
        let one_d = encode_i32(&[4], &[1, 2, 3, 4]);
        let header = std::str::from_utf8(&one_d[10..one_d.len() - 16]).unwrap();
        assert!(header.contains("'shape': (4,)"));
    }

    #[test]
    fn round_trip() {
        let data = vec![-1, 0, i32::MAX, i32::MIN, 7, 8];
        let array = decode_i32(&encode_i32(&[3, 2], &data)).unwrap();
        assert_eq!(array.shape, vec![3, 2]);
        assert_eq!(array.data, data);
    }

    #[test]
    fn truncated_file_is_an_error_with_offset() {
        let bytes = encode_i32(&[4, 3], &[5; 12]);
        let err = decode_i32(&bytes[..bytes.len() - 3]).unwrap_err();
        assert!(err.message.contains("declares 12 elements"), "{err:?}");
        assert_eq!(err.offset, 128, "the data starts after the 128-byte header");
    }

    #[test]
    fn huge_declared_shape_does_not_allocate() {
        let mut bytes = encode_i32(&[1], &[0]);
        let header = String::from_utf8_lossy(&bytes[10..74]).replace("(1,)", "(9999999999999,)");
        let header = &header[..64];
        bytes.splice(10..74, header.bytes());
        assert!(decode_i32(&bytes).is_err());
    }

    #[test]
    fn wrong_dtype_is_named() {
        let mut bytes = encode_i32(&[1], &[0]);
        let at = bytes.windows(3).position(|w| w == b"<i4").unwrap();
        bytes[at + 1] = b'f';
        let err = decode_i32(&bytes).unwrap_err();
        assert!(err.message.contains("'<f4'"), "{err:?}");
    }
}
