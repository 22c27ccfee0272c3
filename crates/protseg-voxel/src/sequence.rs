//! Sequences of frames: a directory in natural name order, a glob pattern, or a
//! `manifest.json`; frames are read one at a time, on demand.

use crate::frame::{Frame, ReadOptions, frame_extension, read_frame};
use crate::{Error, read_file};
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

/// A sequence: the frame files in temporal order.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// The frame files.
    pub paths: Vec<PathBuf>,
    /// A stem per frame (the file stem), used to name per-frame outputs.
    pub stems: Vec<String>,
    /// Files of the directory that were passed over (another extension than the frames').
    pub ignored: Vec<PathBuf>,
}

impl Sequence {
    /// Opens `input`: a frame file (a one-frame sequence), a directory of frame files (of one
    /// format: a single file of another frame extension is passed over and listed in
    /// [`Sequence::ignored`], frames of two formats are refused), a fixture directory (its
    /// `manifest.json`), a glob pattern (`*`, `?`, `[...]`), or a `manifest.json` whose
    /// `"frames"` lists file names relative to it, or stems of a fixture's
    /// `frames/<stem>.npy`.
    pub fn open(input: &Path) -> Result<Self, Error> {
        let text = input.to_string_lossy();
        if input.file_name().is_some_and(|n| n == "manifest.json") {
            return Self::from_manifest(input);
        }
        if input.is_dir() {
            return Self::from_dir(input);
        }
        if text.contains(['*', '?', '[']) && !input.exists() {
            return Self::from_glob(input);
        }
        if input.is_file() {
            return Self::from_paths(vec![input.to_path_buf()], Vec::new(), input);
        }
        Err(Error::io(
            input,
            std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or directory"),
        ))
    }

    fn from_paths(
        mut paths: Vec<PathBuf>,
        ignored: Vec<PathBuf>,
        input: &Path,
    ) -> Result<Self, Error> {
        if paths.is_empty() {
            return Err(Error::content(
                input,
                "no frame files (.npy, .xyz, .txt, .csv, .ply, .binvox, .obj, .off) found",
            ));
        }
        paths.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
        let stems = stems_of(&paths, input)?;
        Ok(Sequence {
            paths,
            stems,
            ignored,
        })
    }

    fn from_dir(dir: &Path) -> Result<Self, Error> {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        let mut counts: Vec<(String, usize)> = Vec::new();
        for f in &files {
            if let Some(ext) = frame_extension(f) {
                match counts.iter_mut().find(|(e, _)| *e == ext) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((ext, 1)),
                }
            }
        }
        let manifest = dir.join("manifest.json");
        if counts.is_empty() && manifest.is_file() {
            // A fixture folder (manifest.json, frames/, truth/): its manifest lists the frames.
            return Self::from_manifest(&manifest);
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let Some((ext, most)) = counts.first().cloned() else {
            return Self::from_paths(Vec::new(), files, dir);
        };
        // One stray file of another format (a bones file beside meshes, a preview) is
        // passed over; frames of two formats are a mixed folder, and which to take is the
        // user's choice.
        if counts[1..].iter().any(|&(_, n)| n >= 2 || n == most) {
            let held: Vec<String> = counts.iter().map(|(e, n)| format!("{n} .{e}")).collect();
            return Err(Error::content(
                dir,
                format!(
                    "holds frames of {} formats ({}), and a sequence is of one format: name the one to segment with a glob, e.g. '{}'",
                    counts.len(),
                    held.join(", "),
                    dir.join(format!("*.{ext}")).display()
                ),
            ));
        }
        let (paths, ignored) = files
            .into_iter()
            .partition(|f| frame_extension(f).as_deref() == Some(ext.as_str()));
        Self::from_paths(paths, ignored, dir)
    }

    fn from_glob(pattern: &Path) -> Result<Self, Error> {
        let text = pattern.to_string_lossy();
        let entries = glob::glob(&text)
            .map_err(|e| Error::content(pattern, format!("bad glob pattern: {e}")))?;
        let mut paths = Vec::new();
        for entry in entries {
            let path =
                entry.map_err(|e| Error::io(e.path(), std::io::Error::other(e.to_string())))?;
            if path.is_file() && frame_extension(&path).is_some() {
                paths.push(path);
            }
        }
        Self::from_paths(paths, Vec::new(), pattern)
    }

    fn from_manifest(path: &Path) -> Result<Self, Error> {
        let bytes = read_file(path)?;
        let value: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| Error::Line {
            path: path.to_path_buf(),
            line: e.line() as u64,
            message: e.to_string(),
        })?;
        let frames = value
            .get("frames")
            .and_then(|f| f.as_array())
            .ok_or_else(|| Error::content(path, "a manifest needs a \"frames\" list"))?;
        let base = path.parent().unwrap_or(Path::new("."));
        let mut paths = Vec::with_capacity(frames.len());
        for f in frames {
            let name = f
                .as_str()
                .ok_or_else(|| Error::content(path, "\"frames\" must hold strings"))?;
            let direct = base.join(name);
            let fixture = base.join("frames").join(format!("{name}.npy"));
            paths.push(if direct.is_file() || !fixture.is_file() {
                direct
            } else {
                fixture
            });
        }
        if paths.is_empty() {
            return Err(Error::content(path, "the manifest lists no frames"));
        }
        // The manifest's order is the temporal order: keep it.
        let stems = stems_of(&paths, path)?;
        Ok(Sequence {
            paths,
            stems,
            ignored: Vec::new(),
        })
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        self.paths.len()
    }

    /// Whether there are no frames (never, for an opened sequence).
    pub fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    /// Reads frame `index`.
    pub fn read(&self, index: usize, options: &ReadOptions) -> Result<Frame, Error> {
        read_frame(&self.paths[index], options)
    }

    /// The frames one at a time, each read when it is reached.
    pub fn frames<'a>(
        &'a self,
        options: &'a ReadOptions,
    ) -> impl Iterator<Item = Result<Frame, Error>> + 'a {
        (0..self.len()).map(move |i| self.read(i, options))
    }
}

/// The file stem of every path, refusing two equal stems (their outputs would collide).
fn stems_of(paths: &[PathBuf], input: &Path) -> Result<Vec<String>, Error> {
    let stems: Vec<String> = paths
        .iter()
        .map(|p| {
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
        .collect();
    let mut sorted = stems.clone();
    sorted.sort();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::content(
            input,
            format!(
                "two frames share the stem '{}': outputs would collide",
                w[0]
            ),
        ));
    }
    Ok(stems)
}

/// Natural order: runs of digits compare as numbers (`frame2` < `frame10`), the rest as text.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(p), Some(q)) if p.is_ascii_digit() && q.is_ascii_digit() => {
                let nx = x.iter().take_while(|c| c.is_ascii_digit()).count();
                let ny = y.iter().take_while(|c| c.is_ascii_digit()).count();
                let (dx, dy) = (trim_zeros(&x[..nx]), trim_zeros(&y[..ny]));
                let order = dx.len().cmp(&dy.len()).then(dx.cmp(dy));
                if order != Ordering::Equal {
                    return order;
                }
                x = &x[nx..];
                y = &y[ny..];
            }
            (Some(p), Some(q)) => {
                if p != q {
                    return p.cmp(q);
                }
                x = &x[1..];
                y = &y[1..];
            }
        }
    }
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let k = d.iter().take_while(|&&c| c == b'0').count();
    &d[k..]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec![
            "frame10.npy",
            "frame2.npy",
            "frame1.npy",
            "frame02b.npy",
            "a.npy",
        ];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            v,
            vec![
                "a.npy",
                "frame1.npy",
                "frame2.npy",
                "frame02b.npy",
                "frame10.npy"
            ]
        );
        assert_eq!(natural_cmp("f007", "f7"), "f007".cmp("f7"));
    }

    /// A scratch folder holding the named files, each with some content.
    fn folder(name: &str, files: &[&str]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("protseg-seq-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for f in files {
            std::fs::write(dir.join(f), b"0 0 0\n").unwrap();
        }
        dir
    }

    #[test]
    fn a_folder_of_two_formats_is_refused_with_what_it_holds() {
        let dir = folder(
            "mixed",
            &["0.npy", "1.npy", "2.xyz", "3.xyz", "4.csv", "5.csv"],
        );
        let e = Sequence::open(&dir).unwrap_err().to_string();
        assert!(e.contains("3 formats (2 .csv, 2 .npy, 2 .xyz)"), "{e}");
        assert!(e.contains("*.csv"), "{e}");
        // Named by a glob, one format is taken.
        let seq = Sequence::open(&dir.join("*.npy")).unwrap();
        assert_eq!(seq.stems, ["0", "1"]);
        let one_each = folder("one-each", &["0.npy", "1.csv"]);
        assert!(Sequence::open(&one_each).is_err(), "a tie is mixed too");
        std::fs::remove_dir_all(dir).unwrap();
        std::fs::remove_dir_all(one_each).unwrap();
    }

    #[test]
    fn a_single_file_of_another_format_is_passed_over() {
        let dir = folder("stray", &["0001.obj", "0002.obj", "bones.txt"]);
        let seq = Sequence::open(&dir).unwrap();
        assert_eq!(seq.stems, ["0001", "0002"]);
        assert_eq!(seq.ignored, [dir.join("bones.txt")]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_fixture_folder_is_read_through_its_manifest() {
        let dir = folder("fixture", &[]);
        std::fs::create_dir_all(dir.join("frames")).unwrap();
        for stem in ["b", "a"] {
            std::fs::write(dir.join("frames").join(format!("{stem}.npy")), b"").unwrap();
        }
        std::fs::write(dir.join("manifest.json"), br#"{"frames": ["b", "a"]}"#).unwrap();
        let seq = Sequence::open(&dir).unwrap();
        assert_eq!(seq.stems, ["b", "a"], "the manifest's order");
        assert_eq!(seq.paths[0], dir.join("frames").join("b.npy"));
        std::fs::remove_dir_all(dir).unwrap();
    }
}
