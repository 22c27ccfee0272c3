//! Bone weights of a smooth skinning decomposition (SSD, Le and Deng), as the text files of
//! their tool write them: after the `*BONEANIMATION` blocks comes
//! `*VERTEXWEIGHTS, NVERTICES=N`, then one line per vertex, `vertex bone weight bone weight ...`
//! (zero-based). The bone of largest weight is the rigid link a vertex belongs to: the ground
//! truth of the paper's third experiment.

use crate::{Error, ParseError, read_file};
use std::path::Path;

/// Per vertex, the bone of largest weight (ties to the lower bone).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoneLabels {
    /// One bone per vertex, in vertex order.
    pub labels: Vec<i32>,
    /// Bones: one more than the largest bone index named.
    pub bones: usize,
}

/// Reads an SSD file's vertex weights.
pub fn read_bone_labels(path: &Path) -> Result<BoneLabels, Error> {
    parse(&read_file(path)?).map_err(|e| e.in_file(path))
}

/// Parses an SSD file's vertex weights. Every vertex `0..N` must appear exactly once, with at
/// least one bone, and every weight must be a finite number.
pub fn parse(bytes: &[u8]) -> Result<BoneLabels, ParseError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| ParseError::byte(e.valid_up_to(), "not UTF-8 text"))?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (start, header) = lines
        .by_ref()
        .find(|(_, l)| l.trim_start().starts_with("*VERTEXWEIGHTS"))
        .ok_or_else(|| ParseError::line(1, "no *VERTEXWEIGHTS section"))?;
    let n: usize = header
        .split("NVERTICES=")
        .nth(1)
        .and_then(|rest| rest.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|digits| digits.parse().ok())
        .ok_or_else(|| ParseError::line(start, "*VERTEXWEIGHTS without NVERTICES=<count>"))?;
    // Bounded by the bytes present: every vertex needs a line of at least four bytes.
    if n > bytes.len() / 4 {
        return Err(ParseError::line(
            start,
            format!("NVERTICES={n} is more than the file can hold"),
        ));
    }
    let mut labels = vec![-1i32; n];
    let mut bones = 0usize;
    for (line, l) in lines {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        if l.starts_with('*') {
            break;
        }
        let mut fields = l.split_whitespace();
        let vertex: usize = fields
            .next()
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| ParseError::line(line, "expected a vertex index"))?;
        if vertex >= n {
            return Err(ParseError::line(
                line,
                format!("vertex {vertex} is beyond NVERTICES={n}"),
            ));
        }
        if labels[vertex] >= 0 {
            return Err(ParseError::line(
                line,
                format!("vertex {vertex} appears twice"),
            ));
        }
        let rest: Vec<&str> = fields.collect();
        if rest.is_empty() || !rest.len().is_multiple_of(2) {
            return Err(ParseError::line(line, "expected pairs of bone and weight"));
        }
        let mut best = (f64::NEG_INFINITY, i32::MAX);
        for pair in rest.chunks(2) {
            let bone: i32 = pair[0].parse().ok().filter(|b| *b >= 0).ok_or_else(|| {
                ParseError::line(line, format!("bone '{}' is not an index", pair[0]))
            })?;
            let weight = crate::finite(pair[1], "weight").map_err(|m| ParseError::line(line, m))?;
            if weight > best.0 || (weight == best.0 && bone < best.1) {
                best = (weight, bone);
            }
            bones = bones.max(bone as usize + 1);
        }
        labels[vertex] = best.1;
    }
    if let Some(missing) = labels.iter().position(|&l| l < 0) {
        return Err(ParseError::line(
            start,
            format!("vertex {missing} of NVERTICES={n} has no weights"),
        ));
    }
    Ok(BoneLabels { labels, bones })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heaviest_bone_of_each_vertex() {
        let text = b"# c\n*BONEANIMATION, BONEINDEX=0, NFRAMES=1\n0 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n*VERTEXWEIGHTS, NVERTICES=3  #(comment)\n0  7 0.8 1 0.2\n2 3 0.5 1 0.5\n1 0 1\n";
        let b = parse(text).unwrap();
        assert_eq!(b.labels, vec![7, 0, 1]);
        assert_eq!(b.bones, 8);
    }

    #[test]
    fn malformed_files_are_errors() {
        for (bad, what) in [
            (&b"nothing here"[..], "VERTEXWEIGHTS"),
            (b"*VERTEXWEIGHTS, NVERTICES=2\n0 1 1\n", "vertex 1"),
            (b"*VERTEXWEIGHTS, NVERTICES=2\n0 1 1\n0 1 1\n", "twice"),
            (b"*VERTEXWEIGHTS, NVERTICES=1\n5 1 1\n", "beyond"),
            (b"*VERTEXWEIGHTS, NVERTICES=1\n0 1\n", "pairs"),
            (b"*VERTEXWEIGHTS, NVERTICES=1\n0 1 nan\n", "weight"),
            (b"*VERTEXWEIGHTS, NVERTICES=1\n0 -1 1\n", "bone"),
            (b"*VERTEXWEIGHTS, NVERTICES=99999999999\n", "more than"),
            (b"*VERTEXWEIGHTS\n0 1 1\n", "NVERTICES"),
            (b"\xff\xfe", "UTF-8"),
        ] {
            let e = parse(bad).unwrap_err();
            assert!(
                e.message.contains(what),
                "{:?}: {}",
                String::from_utf8_lossy(bad),
                e.message
            );
        }
    }
}
