//! binvox occupancy grids (Min's format, as written by `binvox` and read by the Python
//! `binvox` and `binvox_rw` packages).
//!
//! A text header (`#binvox 1`, `dim D W H`, `translate tx ty tz`, `scale s`, `data`) is
//! followed by run-length pairs `(value, count)` over the cells in the order `x`, then `z`,
//! then `y` fastest. The centre of cell `(i, j, k)` is `translate + (ijk + 0.5) * scale / D`
//! (the convention of `binvox_rw`, where `D` is the first dimension).

use crate::ParseError;

/// An occupancy grid from a binvox file.
#[derive(Debug, Clone, PartialEq)]
pub struct Binvox {
    /// Cells along x, y and z.
    pub dims: [usize; 3],
    /// World position of the grid's corner.
    pub translate: [f64; 3],
    /// World size of the grid along its first dimension.
    pub scale: f64,
    /// Occupied cells as `(x, y, z)` indices, in file order.
    pub cells: Vec<[u32; 3]>,
}

impl Binvox {
    /// The world position of the centre of cell `c`.
    pub fn centre(&self, c: [u32; 3]) -> [f64; 3] {
        let unit = self.scale / self.dims[0] as f64;
        [0, 1, 2].map(|k| self.translate[k] + (c[k] as f64 + 0.5) * unit)
    }
}

/// Parses a binvox file.
pub fn parse(bytes: &[u8]) -> Result<Binvox, ParseError> {
    let header = parse_header(bytes)?;
    let [d, w, h] = header.dims;
    let cells = decode_runs(bytes, header.data_start, header.dims)?;
    Ok(Binvox {
        dims: [d, h, w],
        translate: header.translate,
        scale: header.scale,
        cells,
    })
}

/// The lines of a binvox header, one after the other.
struct Lines<'a> {
    bytes: &'a [u8],
    /// Where the next line starts.
    at: usize,
    /// The number of the last line read (1 for the first).
    line_no: usize,
}

impl Lines<'_> {
    /// The next line, trimmed, with its number; an error if the file ends before its newline.
    fn next_line(&mut self) -> Result<(usize, String), ParseError> {
        let rest = &self.bytes[self.at..];
        let end = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| ParseError::byte(self.at, "file ends inside the header"))?;
        let line = String::from_utf8_lossy(&rest[..end]).trim().to_string();
        self.at += end + 1;
        self.line_no += 1;
        Ok((self.line_no, line))
    }
}

/// What a binvox header tells.
struct Header {
    /// The dimensions as the file gives them: `x` (slowest in the data), `z`, then `y`.
    dims: [usize; 3],
    translate: [f64; 3],
    scale: f64,
    /// Where the run-length data starts: after the `data` line.
    data_start: usize,
}

/// The header of the binvox file `bytes`, up to its `data` line; an error for a missing
/// `#binvox` line, a bad or unknown line or no `dim` line.
fn parse_header(bytes: &[u8]) -> Result<Header, ParseError> {
    let mut lines = Lines {
        bytes,
        at: 0,
        line_no: 0,
    };
    let (_, magic) = lines.next_line()?;
    if !magic.starts_with("#binvox") {
        return Err(ParseError::line(1, "not a binvox file (no '#binvox' line)"));
    }
    let (mut dims, mut translate, mut scale) = (None, [0.0; 3], 1.0);
    loop {
        let (n, line) = lines.next_line()?;
        let t: Vec<&str> = line.split_whitespace().collect();
        let numbers = |what: &str, count: usize| -> Result<Vec<f64>, ParseError> {
            if t.len() != count + 1 {
                return Err(ParseError::line(
                    n,
                    format!("'{}' needs {count} numbers", t[0]),
                ));
            }
            t[1..]
                .iter()
                .map(|x| crate::finite(x, what).map_err(|m| ParseError::line(n, m)))
                .collect()
        };
        match t.first().copied() {
            Some("data") => break,
            Some("dim") => {
                let d = numbers("dimension", 3)?;
                if d.iter().any(|&x| x < 1.0 || x.fract() != 0.0 || x > 1e6) {
                    return Err(ParseError::line(
                        n,
                        "dimensions must be whole numbers from 1 to 10^6",
                    ));
                }
                dims = Some([d[0] as usize, d[1] as usize, d[2] as usize]);
            }
            Some("translate") => {
                let v = numbers("translation", 3)?;
                translate = [v[0], v[1], v[2]];
            }
            Some("scale") => {
                scale = numbers("scale", 1)?[0];
                if scale <= 0.0 {
                    return Err(ParseError::line(n, "scale must be positive"));
                }
            }
            None => {}
            Some(other) => {
                return Err(ParseError::line(
                    n,
                    format!("unknown header line '{other}'"),
                ));
            }
        }
    }
    let dims =
        dims.ok_or_else(|| ParseError::line(lines.line_no, "no 'dim' line before 'data'"))?;
    Ok(Header {
        dims,
        translate,
        scale,
        data_start: lines.at,
    })
}

/// The occupied cells, as `(x, y, z)` indices in file order, of the run-length data that
/// starts at byte `at` of `bytes`, for a grid of the file's dimensions `[d, w, h]`; an error
/// for an odd number of bytes, a value other than 0 or 1, or runs that cover more or fewer
/// cells than the grid's.
fn decode_runs(
    bytes: &[u8],
    at: usize,
    [d, w, h]: [usize; 3],
) -> Result<Vec<[u32; 3]>, ParseError> {
    // Raw order: x slowest (size d), then z (size w), then y fastest (size h).
    let total = (d as u128) * (w as u128) * (h as u128);
    let data = &bytes[at..];
    if !data.len().is_multiple_of(2) {
        return Err(ParseError::byte(
            bytes.len() - 1,
            "run-length data has an odd number of bytes",
        ));
    }
    let mut cells = Vec::new();
    let mut index: u128 = 0;
    for (k, pair) in data.chunks_exact(2).enumerate() {
        let (value, count) = (pair[0], pair[1] as u128);
        if value > 1 {
            return Err(ParseError::byte(
                at + 2 * k,
                format!("cell value {value} is neither 0 nor 1"),
            ));
        }
        if index + count > total {
            return Err(ParseError::byte(
                at + 2 * k,
                format!("runs cover more than the {total} cells of the grid"),
            ));
        }
        if value == 1 {
            for i in index..index + count {
                let x = i / (w as u128 * h as u128);
                let z = (i / h as u128) % w as u128;
                let y = i % h as u128;
                cells.push([x as u32, y as u32, z as u32]);
            }
        }
        index += count;
    }
    if index != total {
        return Err(ParseError::byte(
            bytes.len(),
            format!("runs cover {index} of the {total} cells: truncated file"),
        ));
    }
    Ok(cells)
}

/// Encodes grid cells as a cubic binvox grid that holds them all; `pitch` is the world size of
/// a cell and cell `c` has its centre at `pitch * c`, as in [`crate::mesh::Voxelised`].
pub fn encode(cells: &[[i32; 3]], pitch: f64) -> Vec<u8> {
    let lo = [0, 1, 2].map(|k| cells.iter().map(|c| c[k]).min().unwrap_or(0));
    let hi = [0, 1, 2].map(|k| cells.iter().map(|c| c[k]).max().unwrap_or(0));
    let d = (0..3)
        .map(|k| (hi[k] - lo[k] + 1) as usize)
        .max()
        .unwrap_or(1);
    let translate = lo.map(|v| (v as f64 - 0.5) * pitch);
    let mut occupied = vec![false; d * d * d];
    for c in cells {
        let (x, y, z) = (
            (c[0] - lo[0]) as usize,
            (c[1] - lo[1]) as usize,
            (c[2] - lo[2]) as usize,
        );
        occupied[(x * d + z) * d + y] = true;
    }
    let mut out = format!(
        "#binvox 1\ndim {d} {d} {d}\ntranslate {} {} {}\nscale {}\ndata\n",
        translate[0],
        translate[1],
        translate[2],
        pitch * d as f64
    )
    .into_bytes();
    let mut i = 0;
    while i < occupied.len() {
        let v = occupied[i];
        let mut run = 0;
        while i < occupied.len() && occupied[i] == v && run < 255 {
            run += 1;
            i += 1;
        }
        out.push(v as u8);
        out.push(run as u8);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let cells = vec![[0, 0, 0], [2, 1, 0], [1, 1, 1], [-3, 4, 2]];
        let pitch = 0.5;
        let parsed = parse(&encode(&cells, pitch)).unwrap();
        let mut back: Vec<[f64; 3]> = parsed.cells.iter().map(|&c| parsed.centre(c)).collect();
        let mut want: Vec<[f64; 3]> = cells.iter().map(|c| c.map(|v| v as f64 * pitch)).collect();
        let key = |p: &[f64; 3]| (p[0].to_bits(), p[1].to_bits(), p[2].to_bits());
        back.sort_by_key(key);
        want.sort_by_key(key);
        for (a, b) in back.iter().zip(&want) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-12);
            }
        }
        assert_eq!(back.len(), want.len());
    }

    #[test]
    fn errors() {
        assert!(
            parse(b"#binvox 1\ndim 2 2 2\ndata\n\x01\x07").is_err(),
            "truncated"
        );
        assert!(
            parse(b"#binvox 1\ndim 2 2 2\ndata\n\x01\x09").is_err(),
            "too many"
        );
        assert!(
            parse(b"#binvox 1\ndim 2 2 2\ndata\n\x02\x08").is_err(),
            "bad value"
        );
        assert!(parse(b"#binvox 1\ndata\n").is_err(), "no dims");
        assert!(parse(b"#binvox 1\ndim 2 2").is_err(), "no data line");
        assert!(parse(b"#binvox 1\ndim 9999999 2 2\ndata\n").is_err());
        assert!(parse(b"hello").is_err());
    }
}
