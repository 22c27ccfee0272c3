//! NumPy `.npy` arrays (format versions 1.0 to 3.0).
//!
//! The reader takes any array of `bool`, `uint8`, `int32`, `int64`, `float32` or `float64`,
//! of either byte order, in C or Fortran order, and returns it in C order. It checks the
//! declared shape against the bytes actually present before it allocates anything.
//!
//! The writers produce exactly what `numpy.save` writes for a C-ordered little-endian array
//! (version 1.0, header padded with spaces to a multiple of 64 bytes and ended by a newline),
//! so that the output is byte-identical to NumPy's.

use crate::Error;
use std::path::Path;

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// A decoded `int32` array: its shape and its elements in C (row-major) order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayI32 {
    /// The dimensions, outermost first.
    pub shape: Vec<usize>,
    /// The elements in row-major order; `data.len()` is the product of `shape`.
    pub data: Vec<i32>,
}

/// The element types the reader accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `|b1`.
    Bool,
    /// `|u1`.
    U8,
    /// `<i4` or `>i4`.
    I32,
    /// `<i8` or `>i8`.
    I64,
    /// `<f4` or `>f4`.
    F32,
    /// `<f8` or `>f8`.
    F64,
}

impl Dtype {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            Dtype::Bool | Dtype::U8 => 1,
            Dtype::I32 | Dtype::F32 => 4,
            Dtype::I64 | Dtype::F64 => 8,
        }
    }

    /// Whether the values are integers (every dtype but the two float ones).
    pub fn is_integer(self) -> bool {
        !matches!(self, Dtype::F32 | Dtype::F64)
    }
}

/// A decoded array of any accepted dtype, its elements converted to `f64` in C order.
///
/// Every `int32`, `uint8` and `bool` value and every `float32` is exactly representable; an
/// `int64` beyond 2^53 in magnitude is refused rather than rounded.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// The element type in the file.
    pub dtype: Dtype,
    /// The dimensions, outermost first.
    pub shape: Vec<usize>,
    /// The elements in row-major order.
    pub data: Vec<f64>,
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

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

fn encode(
    descr: &str,
    shape: &[usize],
    element_bytes: usize,
    data: impl Iterator<Item = [u8; 8]>,
) -> Vec<u8> {
    let mut header = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': {}, }}",
        shape_text(shape)
    );
    // NumPy pads so that magic (6) + version (2) + length (2) + header is a multiple of 64.
    let unpadded = MAGIC.len() + 4 + header.len() + 1;
    header.extend(std::iter::repeat_n(' ', (64 - unpadded % 64) % 64));
    header.push('\n');
    let count: usize = shape.iter().product();
    let mut out = Vec::with_capacity(10 + header.len() + element_bytes * count);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for bytes in data {
        out.extend_from_slice(&bytes[..element_bytes]);
    }
    out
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
    encode(
        "<i4",
        shape,
        4,
        data.iter().map(|v| {
            let mut b = [0u8; 8];
            b[..4].copy_from_slice(&v.to_le_bytes());
            b
        }),
    )
}

/// Encodes a C-ordered `float64` array of the given shape, as `numpy.save` would.
///
/// # Panics
/// If `data.len()` is not the product of `shape` (a programming error of the caller).
pub fn encode_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "array shape and data length disagree"
    );
    encode("<f8", shape, 8, data.iter().map(|v| v.to_le_bytes()))
}

/// Decodes an `int32` array (C order; either byte order).
pub fn decode_i32(bytes: &[u8]) -> Result<ArrayI32, DecodeError> {
    let (header, data_start) = parse_header(bytes)?;
    if header.dtype != Dtype::I32 {
        return fail(
            10,
            format!("expected int32 ('<i4') elements, found '{}'", header.descr),
        );
    }
    if header.fortran && header.shape.len() > 1 {
        return fail(10, "expected a C-ordered int32 array, found Fortran order");
    }
    let raw = &bytes[data_start..];
    let data = raw
        .chunks_exact(4)
        .map(|c| {
            let b = [c[0], c[1], c[2], c[3]];
            if header.big_endian {
                i32::from_be_bytes(b)
            } else {
                i32::from_le_bytes(b)
            }
        })
        .collect();
    Ok(ArrayI32 {
        shape: header.shape,
        data,
    })
}

/// Decodes any accepted array, converting its elements to `f64` in C order.
pub fn decode(bytes: &[u8]) -> Result<Array, DecodeError> {
    let (header, data_start) = parse_header(bytes)?;
    let raw = &bytes[data_start..];
    let big = header.big_endian;
    // One tight loop per element type, so that each compiles to straight-line conversions.
    let values: Vec<f64> = match header.dtype {
        Dtype::Bool | Dtype::U8 => raw.iter().map(|&b| b as f64).collect(),
        Dtype::I32 => convert(raw, big, |b| i32::from_le_bytes(b) as f64),
        Dtype::F32 => convert(raw, big, |b| f32::from_le_bytes(b) as f64),
        Dtype::F64 => convert(raw, big, f64::from_le_bytes),
        Dtype::I64 => {
            let ints: Vec<i64> = convert(raw, big, i64::from_le_bytes);
            if let Some(i) = ints.iter().position(|x| x.unsigned_abs() > 1 << 53) {
                return fail(
                    data_start + 8 * i,
                    format!("int64 value {} is too large to represent exactly", ints[i]),
                );
            }
            ints.into_iter().map(|x| x as f64).collect()
        }
    };
    let data = if header.fortran && header.shape.len() > 1 {
        fortran_to_c(&values, &header.shape)
    } else {
        values
    };
    Ok(Array {
        dtype: header.dtype,
        shape: header.shape,
        data,
    })
}

/// Converts little-endian (or, with `big`, big-endian) elements of `S` bytes.
fn convert<const S: usize, T>(raw: &[u8], big: bool, from_le: impl Fn([u8; S]) -> T) -> Vec<T> {
    raw.chunks_exact(S)
        .map(|c| {
            let mut b = [0u8; S];
            b.copy_from_slice(c);
            if big {
                b.reverse();
            }
            from_le(b)
        })
        .collect()
}

/// Reorders column-major elements into row-major order.
fn fortran_to_c(values: &[f64], shape: &[usize]) -> Vec<f64> {
    let n = shape.len();
    let mut out = vec![0.0; values.len()];
    let mut index = vec![0usize; n];
    for slot in out.iter_mut() {
        // `index` runs in C order; its Fortran offset has the first axis fastest.
        let mut offset = 0;
        for k in (0..n).rev() {
            offset = offset * shape[k] + index[k];
        }
        *slot = values[offset];
        for k in (0..n).rev() {
            index[k] += 1;
            if index[k] < shape[k] {
                break;
            }
            index[k] = 0;
        }
    }
    out
}

struct Header {
    descr: String,
    dtype: Dtype,
    big_endian: bool,
    fortran: bool,
    shape: Vec<usize>,
}

/// Parses the header and checks that the data that follows has exactly the declared size.
fn parse_header(bytes: &[u8]) -> Result<(Header, usize), DecodeError> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return fail(0, "not a NumPy .npy file (bad magic)");
    }
    let (header_len, header_start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 => {
            if bytes.len() < 12 {
                return fail(8, "truncated header length");
            }
            let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
            (len as usize, 12)
        }
        v => return fail(6, format!("unsupported .npy format version {v}")),
    };
    let data_start = header_start.saturating_add(header_len);
    if bytes.len() < data_start {
        return fail(header_start, "header is longer than the file");
    }
    let text = std::str::from_utf8(&bytes[header_start..data_start])
        .or_else(|_| fail(header_start, "header is not text"))?;
    let missing = |key: &str| DecodeError {
        offset: header_start as u64,
        message: format!("header has no '{key}'"),
    };
    let descr = dict_value(text, "descr")
        .ok_or_else(|| missing("descr"))?
        .trim_matches(|c| c == '\'' || c == '"')
        .to_string();
    let (big_endian, code) = match descr.split_at_checked(1) {
        Some(("<" | "|" | "=", code)) => (false, code),
        Some((">", code)) => (true, code),
        _ => (false, descr.as_str()),
    };
    let dtype = match code {
        "b1" | "?" => Dtype::Bool,
        "u1" => Dtype::U8,
        "i4" => Dtype::I32,
        "i8" => Dtype::I64,
        "f4" => Dtype::F32,
        "f8" => Dtype::F64,
        _ => {
            return fail(
                header_start,
                format!(
                    "unsupported element type '{descr}' (expected bool, uint8, int32, int64, float32 or float64)"
                ),
            );
        }
    };
    let fortran = match dict_value(text, "fortran_order").map(str::trim) {
        Some("True") => true,
        Some("False") => false,
        _ => return Err(missing("fortran_order")),
    };
    let shape = parse_shape(text, header_start)?;
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .and_then(|c| c.checked_mul(dtype.size()))
        .ok_or(DecodeError {
            offset: header_start as u64,
            message: "declared shape overflows".into(),
        })?;
    let available = bytes.len() - data_start;
    if count > available {
        return fail(
            data_start,
            format!(
                "header declares shape {} ({count} bytes of data) but the file holds {available}",
                shape_text(&shape)
            ),
        );
    }
    if count < available {
        return fail(
            data_start + count,
            "trailing bytes after the declared elements",
        );
    }
    Ok((
        Header {
            descr,
            dtype,
            big_endian,
            fortran,
            shape,
        },
        data_start,
    ))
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
        assert!(err.message.contains("declares shape (4, 3)"), "{err:?}");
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
        bytes[at + 1] = b'c';
        let err = decode(&bytes).unwrap_err();
        assert!(
            err.message.contains("unsupported element type '<c4'"),
            "{err:?}"
        );
    }
}
