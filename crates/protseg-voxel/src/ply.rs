//! PLY (Stanford polygon format): point clouds and meshes, ASCII and binary of both byte
//! orders, reading and writing.
//!
//! The reader takes the `x`, `y`, `z` properties of the `vertex` element (any numeric type)
//! and the `vertex_indices` (or `vertex_index`) list of the `face` element; every other
//! element and property is read past and ignored. Counts in the header are checked against
//! the bytes that follow before anything is allocated.

use crate::ParseError;
use crate::mesh::Mesh;
use crate::palette::{self, Rgb};

/// What a PLY file holds, as far as protseg is concerned.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ply {
    /// The vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// The faces, split into fans of triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Whether the file declares a `face` element with at least one face.
    pub has_faces: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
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

    fn decode(self, b: &[u8], big: bool) -> f64 {
        let mut a = [0u8; 8];
        a[..b.len()].copy_from_slice(b);
        if big {
            a[..b.len()].reverse();
        }
        match self {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        }
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar(String, Scalar),
    List(String, Scalar, Scalar),
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// At most this many header bytes.
const MAX_HEADER: usize = 1 << 16;

fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize, usize), ParseError> {
    let window = &bytes[..bytes.len().min(MAX_HEADER)];
    let end = window
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| {
            ParseError::byte(
                0,
                "no 'end_header' in the first 64 KiB: not a PLY file, or a truncated one",
            )
        })?;
    let mut data_start = end + 10;
    if bytes.get(data_start) == Some(&b'\r') {
        data_start += 1;
    }
    if bytes.get(data_start) == Some(&b'\n') {
        data_start += 1;
    }
    let header = std::str::from_utf8(&bytes[..end])
        .map_err(|_| ParseError::byte(0, "header is not text"))?;
    let mut lines = header.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => {
            return Err(ParseError::line(
                1,
                "not a PLY file (first line is not 'ply')",
            ));
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (i, line) in lines {
        let line_no = i + 1;
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", kind, _version] => {
                encoding = Some(match *kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    _ => {
                        return Err(ParseError::line(
                            line_no,
                            format!("unknown PLY format '{kind}'"),
                        ));
                    }
                });
            }
            ["element", name, count] => {
                let count = count.parse().map_err(|_| {
                    ParseError::line(line_no, format!("element count '{count}' is not a count"))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", ct, it, name] => {
                let (c, i) = (Scalar::parse(ct), Scalar::parse(it));
                let (Some(c), Some(i)) = (c, i) else {
                    return Err(ParseError::line(
                        line_no,
                        format!("unknown list types '{ct} {it}'"),
                    ));
                };
                if matches!(c, Scalar::F32 | Scalar::F64) {
                    return Err(ParseError::line(
                        line_no,
                        "a list count must be an integer type",
                    ));
                }
                let e = elements
                    .last_mut()
                    .ok_or_else(|| ParseError::line(line_no, "property before any element"))?;
                e.properties.push(Property::List(name.to_string(), c, i));
            }
            ["property", ty, name] => {
                let ty = Scalar::parse(ty).ok_or_else(|| {
                    ParseError::line(line_no, format!("unknown property type '{ty}'"))
                })?;
                let e = elements
                    .last_mut()
                    .ok_or_else(|| ParseError::line(line_no, "property before any element"))?;
                e.properties.push(Property::Scalar(name.to_string(), ty));
            }
            _ => {
                return Err(ParseError::line(
                    line_no,
                    format!("unrecognised header line '{line}'"),
                ));
            }
        }
    }
    let encoding = encoding.ok_or_else(|| ParseError::line(2, "no 'format' line"))?;
    Ok((encoding, elements, data_start, header.lines().count() + 1))
}

/// A cursor over the data section: binary bytes, or ASCII tokens with their line numbers.
enum Cursor<'a> {
    Binary {
        bytes: &'a [u8],
        at: usize,
        big: bool,
    },
    Ascii {
        tokens: Vec<(usize, &'a str)>,
        at: usize,
    },
}

impl Cursor<'_> {
    fn read(&mut self, ty: Scalar) -> Result<f64, ParseError> {
        match self {
            Cursor::Binary { bytes, at, big } => {
                let end = *at + ty.size();
                let b = bytes
                    .get(*at..end)
                    .ok_or_else(|| ParseError::byte(*at, "file ends inside the data"))?;
                *at = end;
                Ok(ty.decode(b, *big))
            }
            Cursor::Ascii { tokens, at } => {
                let (line, t) = *tokens.get(*at).ok_or_else(|| {
                    ParseError::line(
                        tokens.last().map_or(1, |t| t.0),
                        "file ends inside the data",
                    )
                })?;
                *at += 1;
                let v = crate::finite(t, "value").map_err(|m| ParseError::line(line, m))?;
                if !matches!(ty, Scalar::F32 | Scalar::F64) && v.fract() != 0.0 {
                    return Err(ParseError::line(line, format!("'{t}' is not an integer")));
                }
                Ok(v)
            }
        }
    }

    fn error(&self, message: String) -> ParseError {
        match self {
            Cursor::Binary { at, .. } => ParseError::byte(*at, message),
            Cursor::Ascii { tokens, at } => ParseError::line(
                tokens.get(*at).or(tokens.last()).map_or(1, |t| t.0),
                message,
            ),
        }
    }

    fn remaining(&self) -> usize {
        match self {
            Cursor::Binary { bytes, at, .. } => bytes.len() - at,
            Cursor::Ascii { tokens, at } => tokens.len() - at,
        }
    }
}

/// The layout of an element whose properties are all scalars: its record size and the offset
/// and type of `x`, `y` and `z` (zero when absent; only the vertex element uses them).
struct FixedLayout {
    size: usize,
    axes: [(usize, Scalar); 3],
}

fn fixed_layout(element: &Element) -> Option<FixedLayout> {
    let mut size = 0;
    let mut axes = [(0, Scalar::U8); 3];
    for p in &element.properties {
        let Property::Scalar(name, ty) = p else {
            return None;
        };
        if let Some(k) = ["x", "y", "z"].iter().position(|a| a == name) {
            axes[k] = (size, *ty);
        }
        size += ty.size();
    }
    Some(FixedLayout { size, axes })
}

/// Parses a PLY file.
pub fn parse(bytes: &[u8]) -> Result<Ply, ParseError> {
    let (encoding, elements, data_start, header_lines) = parse_header(bytes)?;
    let mut cursor = data_cursor(bytes, encoding, data_start, header_lines)?;
    let mut ply = Ply::default();
    for element in &elements {
        check_count(element, &cursor)?;
        let is_vertex = element.name == "vertex";
        let is_face = element.name == "face";
        if is_vertex {
            check_vertex(element)?;
            ply.vertices.reserve(element.count);
        }
        if is_face && element.count > 0 {
            ply.has_faces = true;
        }
        if let Cursor::Binary { bytes, at, big } = &mut cursor
            && let Some(fixed) = fixed_layout(element)
        {
            // Records of fixed size: read the coordinates at their offsets, skip the rest.
            let start = *at;
            let end = start + element.count * fixed.size;
            if is_vertex {
                fixed.read_vertices(&bytes[start..end], start, *big, &mut ply.vertices)?;
            }
            *at = end;
            continue;
        }
        read_records(&mut cursor, element, &mut ply)?;
    }
    Ok(ply)
}

/// The cursor over the data section of `bytes`, which starts at byte `data_start` (on the
/// line after the header's `header_lines`) in `encoding`; an error for ASCII data that is
/// not text.
fn data_cursor(
    bytes: &[u8],
    encoding: Encoding,
    data_start: usize,
    header_lines: usize,
) -> Result<Cursor<'_>, ParseError> {
    let data = &bytes[data_start..];
    Ok(match encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(data).map_err(|e| {
                ParseError::byte(data_start + e.valid_up_to(), "ASCII data is not text")
            })?;
            let tokens = text
                .lines()
                .enumerate()
                .flat_map(|(i, l)| l.split_whitespace().map(move |t| (header_lines + i + 1, t)))
                .collect();
            Cursor::Ascii { tokens, at: 0 }
        }
        Encoding::Little | Encoding::Big => Cursor::Binary {
            bytes,
            at: data_start,
            big: encoding == Encoding::Big,
        },
    })
}

/// An error if `element` declares more records than what is left at `cursor` can hold, each
/// at least every scalar and every list count (in bytes, or tokens).
fn check_count(element: &Element, cursor: &Cursor<'_>) -> Result<(), ParseError> {
    let minimum: usize = element
        .properties
        .iter()
        .map(|p| match (p, cursor) {
            (_, Cursor::Ascii { .. }) => 1,
            (Property::Scalar(_, t), _) => t.size(),
            (Property::List(_, c, _), _) => c.size(),
        })
        .sum();
    if element.count.saturating_mul(minimum.max(1)) > cursor.remaining() {
        return Err(cursor.error(format!(
            "element '{}' declares {} records but the file holds at most {}",
            element.name,
            element.count,
            cursor.remaining() / minimum.max(1)
        )));
    }
    Ok(())
}

/// An error if the vertex `element` lacks a scalar `x`, `y` or `z`.
fn check_vertex(element: &Element) -> Result<(), ParseError> {
    let names: Vec<&str> = element
        .properties
        .iter()
        .filter_map(|p| match p {
            Property::Scalar(n, _) => Some(n.as_str()),
            Property::List(..) => None,
        })
        .collect();
    if !["x", "y", "z"].iter().all(|a| names.contains(a)) {
        return Err(ParseError::line(1, "the vertex element lacks x, y or z"));
    }
    Ok(())
}

impl FixedLayout {
    /// Appends to `vertices` the coordinates of the vertex records `records` (binary, of this
    /// layout, big-endian if `big`), which start at byte `start` of the file; an error for a
    /// non-finite coordinate.
    fn read_vertices(
        &self,
        records: &[u8],
        start: usize,
        big: bool,
        vertices: &mut Vec<[f64; 3]>,
    ) -> Result<(), ParseError> {
        for (r, record) in records.chunks_exact(self.size).enumerate() {
            let mut p = [0.0; 3];
            for (k, &(offset, ty)) in self.axes.iter().enumerate() {
                p[k] = ty.decode(&record[offset..offset + ty.size()], big);
            }
            if p.iter().any(|c| !c.is_finite()) {
                return Err(ParseError::byte(
                    start + r * self.size,
                    format!("vertex {r} has a non-finite coordinate"),
                ));
            }
            vertices.push(p);
        }
        Ok(())
    }
}

/// Reads `element`'s records one value at a time from `cursor` into `ply`: a vertex's
/// coordinates and a face's vertex indices (as a fan of triangles), every other value read
/// past; an error for a value that cannot be read, a non-finite coordinate or a bad list.
fn read_records(
    cursor: &mut Cursor<'_>,
    element: &Element,
    ply: &mut Ply,
) -> Result<(), ParseError> {
    let is_vertex = element.name == "vertex";
    let is_face = element.name == "face";
    let axis = |name: &str| ["x", "y", "z"].iter().position(|a| *a == name);
    let mut face = Vec::new();
    for _ in 0..element.count {
        let mut p = [0.0; 3];
        for property in &element.properties {
            match property {
                Property::Scalar(name, ty) => {
                    let v = cursor.read(*ty)?;
                    if is_vertex && let Some(k) = axis(name) {
                        if !v.is_finite() {
                            return Err(cursor.error(format!(
                                "vertex {} has a non-finite {name}",
                                ply.vertices.len()
                            )));
                        }
                        p[k] = v;
                    }
                }
                Property::List(name, count_ty, item_ty) => {
                    let wanted = is_face && (name == "vertex_indices" || name == "vertex_index");
                    read_list(cursor, *count_ty, *item_ty, wanted, &mut face)?;
                    if wanted {
                        push_fan(cursor, &face, ply)?;
                    }
                }
            }
        }
        if is_vertex {
            ply.vertices.push(p);
        }
    }
    Ok(())
}

/// Reads a list from `cursor`, its length as `count_ty` and its items as `item_ty`, the items
/// into `items` (cleared first) if `wanted`; an error for a negative length or an item that
/// cannot be read.
fn read_list(
    cursor: &mut Cursor<'_>,
    count_ty: Scalar,
    item_ty: Scalar,
    wanted: bool,
    items: &mut Vec<f64>,
) -> Result<(), ParseError> {
    let n = cursor.read(count_ty)?;
    if n < 0.0 {
        return Err(cursor.error(format!("negative list length {n}")));
    }
    let n = n as usize;
    items.clear();
    for _ in 0..n {
        let v = cursor.read(item_ty)?;
        if wanted {
            items.push(v);
        }
    }
    Ok(())
}

/// Appends the face `face` (vertex indices) to `ply`'s triangles as a fan; an error, told at
/// `cursor`, for fewer than three vertices or an index outside the vertices read.
fn push_fan(cursor: &Cursor<'_>, face: &[f64], ply: &mut Ply) -> Result<(), ParseError> {
    if face.len() < 3 {
        return Err(cursor.error(format!(
            "a face needs at least three vertices, found {}",
            face.len()
        )));
    }
    let nv = ply.vertices.len() as f64;
    if let Some(bad) = face.iter().find(|&&i| i < 0.0 || i >= nv) {
        return Err(cursor.error(format!("face index {bad} is outside the {nv} vertices")));
    }
    for k in 1..face.len() - 1 {
        ply.triangles
            .push([face[0] as u32, face[k] as u32, face[k + 1] as u32]);
    }
    Ok(())
}

/// Encodes a labelled point cloud as binary little-endian PLY: `float x, y, z`, `int label`
/// and `uchar red, green, blue` from the [`palette`] (the same label has the same colour in
/// every file). `float` coordinates are what MeshLab, Blender, ParaView and Open3D all read.
///
/// # Panics
/// If `labels` and `points` differ in length (a programming error of the caller).
pub fn encode_labelled_points(points: &[[f64; 3]], labels: &[i32]) -> Vec<u8> {
    assert_eq!(points.len(), labels.len(), "one label per point");
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by protseg {}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty int label\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
        env!("CARGO_PKG_VERSION"),
        points.len()
    );
    let mut out = Vec::with_capacity(header.len() + points.len() * 19);
    out.extend_from_slice(header.as_bytes());
    for (p, &l) in points.iter().zip(labels) {
        for c in p {
            out.extend_from_slice(&(*c as f32).to_le_bytes());
        }
        out.extend_from_slice(&l.to_le_bytes());
        out.extend_from_slice(&palette::colour(l));
    }
    out
}

/// A triangle mesh as binary little-endian PLY: `double` coordinates, `red green blue` per
/// vertex (`colours`, one per vertex), and the faces as `vertex_indices` lists.
pub fn encode_mesh(mesh: &Mesh, colours: &[Rgb]) -> Vec<u8> {
    assert_eq!(mesh.vertices.len(), colours.len(), "one colour per vertex");
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by protseg {}\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        env!("CARGO_PKG_VERSION"),
        mesh.vertices.len(),
        mesh.triangles.len()
    );
    let mut out =
        Vec::with_capacity(header.len() + mesh.vertices.len() * 27 + mesh.triangles.len() * 13);
    out.extend_from_slice(header.as_bytes());
    for (p, c) in mesh.vertices.iter().zip(colours) {
        for x in p {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(c);
    }
    for t in &mesh.triangles {
        out.push(3);
        for &i in t {
            out.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII: &[u8] = b"ply\nformat ascii 1.0\ncomment hi\nelement vertex 4\nproperty double x\nproperty float y\nproperty int z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nelement edge 1\nproperty int a\nproperty int b\nend_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n0.5 1 7 4\n4 0 1 2 3\n0 1\n";

    #[test]
    fn ascii_mesh_with_extra_properties() {
        let p = parse(ASCII).unwrap();
        assert_eq!(p.vertices[3], [0.5, 1.0, 7.0]);
        assert_eq!(p.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(p.has_faces);
    }

    fn binary(big: bool) -> Vec<u8> {
        let order = if big { "big" } else { "little" };
        let mut b = format!("ply\nformat binary_{order}_endian 1.0\nelement vertex 2\nproperty float x\nproperty short y\nproperty double z\nproperty list uchar int junk\nend_header\n").into_bytes();
        let put = |b: &mut Vec<u8>, bytes: &[u8]| {
            let mut v = bytes.to_vec();
            if big {
                v.reverse();
            }
            b.extend(v);
        };
        for (x, y, z) in [(1.5f32, -2i16, 3.25f64), (4.0, 5, -6.5)] {
            put(&mut b, &x.to_le_bytes());
            put(&mut b, &y.to_le_bytes());
            put(&mut b, &z.to_le_bytes());
            b.push(2);
            put(&mut b, &7i32.to_le_bytes());
            put(&mut b, &8i32.to_le_bytes());
        }
        b
    }

    #[test]
    fn binary_both_endiannesses() {
        for big in [false, true] {
            let p = parse(&binary(big)).unwrap();
            assert_eq!(p.vertices, vec![[1.5, -2.0, 3.25], [4.0, 5.0, -6.5]]);
            assert!(!p.has_faces);
        }
    }

    #[test]
    fn truncation_and_lies_are_errors() {
        let b = binary(false);
        let e = parse(&b[..b.len() - 3]).unwrap_err();
        assert!(e.message.contains("ends inside"), "{e:?}");
        let lie = String::from_utf8_lossy(&b).replace("vertex 2", "vertex 2000000000");
        let e = parse(lie.as_bytes()).unwrap_err();
        assert!(e.message.contains("declares 2000000000 records"), "{e:?}");
        assert!(
            parse(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n")
                .is_err()
        );
        assert!(parse(b"plx\n").is_err());
        let nan = String::from_utf8_lossy(ASCII).replace("0.5 1 7 4", "nan 1 7 4");
        assert!(parse(nan.as_bytes()).is_err());
        let bad_face = String::from_utf8_lossy(ASCII).replace("4 0 1 2 3", "4 0 1 2 9");
        assert!(parse(bad_face.as_bytes()).is_err());
    }

    #[test]
    fn labelled_points_read_back() {
        let bytes = encode_labelled_points(&[[1.0, 2.0, 3.0], [0.5, 0.25, -1.0]], &[3, -1]);
        let p = parse(&bytes).unwrap();
        assert_eq!(p.vertices, vec![[1.0, 2.0, 3.0], [0.5, 0.25, -1.0]]);
    }
}
