//! Points as text (`.xyz`, `.txt`, `.csv`): one point per line, numbers separated by spaces,
//! tabs, commas or semicolons. `#` starts a comment; blank lines are skipped; the first
//! non-comment line may be a header (it is skipped when it is not numeric). A line may carry
//! more than three numbers (normals, colours): the first three are the point.

use crate::{ParseError, finite};

/// Parses text points.
pub fn parse_points(bytes: &[u8]) -> Result<Vec<[f64; 3]>, ParseError> {
    let text = crate::text_of(bytes)?;
    let mut points = Vec::with_capacity(bytes.len() / 16);
    let mut seen_data = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut tokens = line
            .split(|c: char| c.is_ascii_whitespace() || c == ',' || c == ';')
            .filter(|t| !t.is_empty());
        let mut p = [0.0; 3];
        let mut found = 0;
        for (k, t) in tokens.by_ref().take(3).enumerate() {
            match finite(t, "coordinate") {
                Ok(v) => p[k] = v,
                // The first line may be a header of column names.
                Err(_) if !seen_data && k == 0 => break,
                Err(m) => return Err(ParseError::line(i + 1, m)),
            }
            found = k + 1;
        }
        let header = !seen_data && found == 0;
        seen_data = true;
        if header {
            continue;
        }
        if found < 3 {
            return Err(ParseError::line(
                i + 1,
                format!("expected three coordinates, found {found}"),
            ));
        }
        points.push(p);
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separators_comments_and_header() {
        let text = b"x,y,z\n# a comment\n1,2,3\n4\t5\t6 # trailing\n\n7 8 9 0.5 0.5 0.5\n";
        let p = parse_points(text).unwrap();
        assert_eq!(p, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
    }

    #[test]
    fn bad_lines_are_named() {
        let e = parse_points(b"1 2 3\n4 5\n").unwrap_err();
        assert_eq!(e.at, crate::Location::Line(2));
        let e = parse_points(b"1 2 3\n4 nan 6\n").unwrap_err();
        assert!(e.message.contains("not a finite number"), "{e:?}");
        let e = parse_points(b"1 2 3\nx y z\n").unwrap_err();
        assert_eq!(e.at, crate::Location::Line(2), "a header only at the top");
        assert!(parse_points(b"\xff\xfe").is_err());
    }
}
