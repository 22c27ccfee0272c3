//! Object File Format (`.off`) meshes: a header line `OFF` (or `COFF`, `NOFF`, `CNOFF`, and
//! the counts may follow on the same line), the counts `vertices faces edges`, one vertex per
//! line (extra numbers such as colours ignored), then one face per line as `n i1 ... in`
//! (polygons split into a fan of triangles; a colour after the indices ignored). `#` starts a
//! comment; blank lines are skipped.

use crate::ParseError;
use crate::mesh::Mesh;

/// Parses an OFF file.
pub fn parse(bytes: &[u8]) -> Result<Mesh, ParseError> {
    let text = crate::text_of(bytes)?;
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let tokens: Vec<&str> = l
            .split('#')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .collect();
        (!tokens.is_empty()).then_some((i + 1, tokens))
    });
    let end = text.lines().count().max(1);
    let (line, mut header) = lines
        .next()
        .ok_or_else(|| ParseError::line(1, "empty file"))?;
    let magic = header.remove(0);
    if !["OFF", "COFF", "NOFF", "CNOFF"].contains(&magic) {
        return Err(ParseError::line(
            line,
            format!("expected 'OFF', found '{magic}'"),
        ));
    }
    let (line, counts) = if header.is_empty() {
        lines
            .next()
            .ok_or_else(|| ParseError::line(end, "file ends before the counts"))?
    } else {
        (line, header)
    };
    let count = |k: usize, what: &str| -> Result<usize, ParseError> {
        let t = counts
            .get(k)
            .ok_or_else(|| ParseError::line(line, format!("missing {what}")))?;
        t.parse()
            .map_err(|_| ParseError::line(line, format!("{what} '{t}' is not a count")))
    };
    let (nv, nf) = (count(0, "vertex count")?, count(1, "face count")?);
    // Each vertex line takes at least six bytes ("0 0 0\n"), each face line eight.
    if nv.saturating_mul(6).saturating_add(nf.saturating_mul(8)) > bytes.len() {
        return Err(ParseError::line(
            line,
            format!(
                "{nv} vertices and {nf} faces cannot fit in {} bytes",
                bytes.len()
            ),
        ));
    }
    let mut mesh = Mesh {
        vertices: Vec::with_capacity(nv),
        triangles: Vec::with_capacity(nf),
    };
    for _ in 0..nv {
        let (line, tokens) = lines.next().ok_or_else(|| {
            ParseError::line(
                end,
                format!("file ends after {} of {nv} vertices", mesh.vertices.len()),
            )
        })?;
        if tokens.len() < 3 {
            return Err(ParseError::line(line, "a vertex needs three coordinates"));
        }
        let mut p = [0.0; 3];
        for (slot, t) in p.iter_mut().zip(&tokens) {
            *slot = crate::finite(t, "coordinate").map_err(|m| ParseError::line(line, m))?;
        }
        mesh.vertices.push(p);
    }
    for f in 0..nf {
        let (line, tokens) = lines
            .next()
            .ok_or_else(|| ParseError::line(end, format!("file ends after {f} of {nf} faces")))?;
        let n: usize = tokens[0].parse().map_err(|_| {
            ParseError::line(line, format!("face size '{}' is not a count", tokens[0]))
        })?;
        if n < 3 || tokens.len() < n + 1 {
            return Err(ParseError::line(
                line,
                format!("a face of {n} vertices needs {n} indices after its size"),
            ));
        }
        let mut face = Vec::with_capacity(n);
        for t in &tokens[1..=n] {
            let i: usize = t
                .parse()
                .map_err(|_| ParseError::line(line, format!("face index '{t}' is not an index")))?;
            if i >= nv {
                return Err(ParseError::line(
                    line,
                    format!("face index {i} is outside the {nv} vertices"),
                ));
            }
            face.push(i as u32);
        }
        for k in 1..n - 1 {
            mesh.triangles.push([face[0], face[k], face[k + 1]]);
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_polygons_and_skips_colours() {
        let m = parse(b"OFF\n# square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0 \n4 0 1 2 3 255 0 0\n")
            .unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        let same_line = parse(b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(same_line.triangles.len(), 1);
    }

    #[test]
    fn errors() {
        assert!(parse(b"").is_err());
        assert!(parse(b"PLY\n").is_err());
        let e = parse(b"OFF\n3 1 0\n0 0 0\n1 0 0\n# padding that keeps the counts plausible\n")
            .unwrap_err();
        assert!(e.message.contains("ends after 2 of 3 vertices"), "{e:?}");
        assert!(parse(b"OFF\n3 1 0\n0 0 0\n1 0 0\n").is_err());
        let e = parse(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap_err();
        assert_eq!(e.at, crate::Location::Line(6));
        assert!(
            parse(b"OFF\n99999999 1 0\n").is_err(),
            "a count larger than the file"
        );
    }
}
