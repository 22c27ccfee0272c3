//! Wavefront OBJ meshes: `v` and `f` lines, the rest ignored.
//!
//! Vertices keep their order in the file, across groups and objects, so that vertex `i` of
//! every frame of a sequence with fixed connectivity is the same point of the body (a loader
//! that re-indexes vertices per group or in order of use would lose that correspondence).
//! Faces may be polygons (split into a fan of triangles) and use `v/vt/vn` forms and negative
//! (relative) indices.

use crate::ParseError;
use crate::mesh::Mesh;

/// Parses an OBJ file.
pub fn parse(bytes: &[u8]) -> Result<Mesh, ParseError> {
    let text = crate::text_of(bytes)?;
    let mut mesh = Mesh::default();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("");
        let mut tokens = line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for slot in &mut p {
                    let t = tokens.next().ok_or_else(|| {
                        ParseError::line(line_no, "a vertex needs three coordinates")
                    })?;
                    *slot =
                        crate::finite(t, "coordinate").map_err(|m| ParseError::line(line_no, m))?;
                }
                mesh.vertices.push(p);
            }
            Some("f") => {
                let n = mesh.vertices.len() as i64;
                let mut face = Vec::new();
                for t in tokens {
                    let index = t.split('/').next().unwrap_or("");
                    let k: i64 = index.parse().map_err(|_| {
                        ParseError::line(line_no, format!("face index '{t}' is not an integer"))
                    })?;
                    let resolved = if k > 0 { k - 1 } else { n + k };
                    if k == 0 || resolved < 0 || resolved >= n {
                        return Err(ParseError::line(
                            line_no,
                            format!("face index {k} is outside the {n} vertices read so far"),
                        ));
                    }
                    face.push(resolved as u32);
                }
                if face.len() < 3 {
                    return Err(ParseError::line(
                        line_no,
                        "a face needs at least three vertices",
                    ));
                }
                for k in 1..face.len() - 1 {
                    mesh.triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_negative_indices_and_slashes() {
        let m = parse(b"# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng a\nf 1/1/1 2//2 3 4\nf -4 -3 -2\nvn 0 0 1\n").unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"v 0 0 0\nv 1 0\n").unwrap_err();
        assert_eq!(e.at, crate::Location::Line(2));
        let e = parse(b"v 0 0 0\nf 1 2 3\n").unwrap_err();
        assert!(e.message.contains("outside the 1 vertices"), "{e:?}");
        assert!(parse(b"v 0 0 inf\n").is_err());
        assert!(parse(b"v 0 0 0\nv 0 0 0\nf 1 2\n").is_err());
    }
}
