//! `protseg view`: a finished run as one self-contained HTML page (`viewer.html` beside this
//! file, with the run's data inlined as JSON): no network, no library, any browser.
//!
//! Every frame's points are quantised to 16 bits per coordinate over the box of the whole
//! sequence (an error of at most 1/131070 of its extent, well under a voxel) and its labels
//! stored as 16-bit integers, both base64-encoded; a frame of more than `max_points` points is
//! thinned evenly. Colours are [`protseg_voxel::palette`]'s, as in `protseg render` and the
//! PLY export.

use crate::export::RunFrames;
use crate::pictures::{read_models, read_trajectories, up_axis};
use base64::Engine as _;
use protseg_run::run_dir::{EVENTS, MODEL, TRAJECTORIES};
use protseg_voxel::{Error, palette, read_file, write_atomic};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The page, with `/*PROTSEG_DATA*/` where the data goes.
const PAGE: &str = include_str!("viewer.html");

/// What to put in the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The frames: the run's recorded input when `None`.
    pub input: Option<PathBuf>,
    /// Points per frame at most.
    pub max_points: usize,
    /// The world axis that points up (0, 1, 2); `None` chooses with [`up_axis`].
    pub up: Option<usize>,
    /// Replace the page if it exists ([`protseg_run::target`]).
    pub force: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            input: None,
            max_points: 20_000,
            up: None,
            force: false,
        }
    }
}

/// What the page holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// Frames.
    pub frames: usize,
    /// Points over all frames, after thinning.
    pub points: usize,
    /// Frames that were thinned.
    pub thinned: usize,
    /// The page's size in bytes.
    pub bytes: usize,
}

/// Every `stride`-th index of `0..n` such that at most `max` remain.
fn thinned(n: usize, max: usize) -> Vec<usize> {
    let stride = n.div_ceil(max.max(1)).max(1);
    (0..n).step_by(stride).collect()
}

/// A run's frames as drawn: each frame's voxels, the points drawn of them and their labels;
/// the box of all drawn points; whether the first frame was a mesh.
struct Drawn {
    lo: [f64; 3],
    hi: [f64; 3],
    first_mesh: bool,
    frames: Vec<DrawnFrame>,
}

/// A frame's voxels, the points drawn of them and their labels.
type DrawnFrame = (usize, Vec<[f64; 3]>, Vec<i32>);

impl Drawn {
    /// Every frame of `run` read and thinned to at most `max_points` points.
    fn read(
        run: &RunFrames,
        max_points: usize,
        on_frame: &mut dyn FnMut(usize, usize),
    ) -> Result<Drawn, Error> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut first_mesh = false;
        let mut frames = Vec::with_capacity(run.len());
        for t in 0..run.len() {
            let (frame, labels) = run.labelled(t)?;
            if t == 0 {
                first_mesh = frame.format.is_mesh();
            }
            let keep = thinned(frame.points.len(), max_points);
            let points: Vec<[f64; 3]> = keep.iter().map(|&i| frame.points[i]).collect();
            let labels: Vec<i32> = keep.iter().map(|&i| labels[i]).collect();
            for p in &points {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            frames.push((frame.points.len(), points, labels));
            on_frame(t + 1, run.len());
        }
        Ok(Drawn {
            lo,
            hi,
            first_mesh,
            frames,
        })
    }
}

/// Each drawn frame as the page's JSON (points quantised to 16 bits over the box `lo`,
/// `span`; labels as 16-bit integers; both base64), and the points of each label.
fn encode(
    run: &RunFrames,
    frames: &[DrawnFrame],
    lo: &[f64; 3],
    span: &[f64],
) -> (Vec<Value>, BTreeMap<i32, usize>) {
    let b64 = base64::engine::general_purpose::STANDARD;
    let mut counts: BTreeMap<i32, usize> = BTreeMap::new();
    let mut encoded = Vec::with_capacity(frames.len());
    for (t, (voxels, points, labels)) in frames.iter().enumerate() {
        let mut xyz = Vec::with_capacity(points.len() * 6);
        for p in points {
            for a in 0..3 {
                let q = ((p[a] - lo[a]) / span[a] * 65535.0)
                    .round()
                    .clamp(0.0, 65535.0) as u16;
                xyz.extend_from_slice(&q.to_le_bytes());
            }
        }
        let mut ids = Vec::with_capacity(labels.len() * 2);
        for &l in labels {
            let l = i16::try_from(l).unwrap_or(i16::MAX);
            ids.extend_from_slice(&l.to_le_bytes());
            *counts.entry(i32::from(l)).or_default() += 1;
        }
        encoded.push(json!({
            "stem": run.stem(t),
            "voxels": voxels,
            "points": b64.encode(&xyz),
            "labels": b64.encode(&ids),
        }));
    }
    (encoded, counts)
}

/// Writes the page for the run in `dir` to `out`; `on_frame(done, total)` after each frame.
pub fn write_page(
    dir: &Path,
    out: &Path,
    options: &Options,
    on_frame: &mut dyn FnMut(usize, usize),
) -> Result<Written, Error> {
    protseg_run::target::file(out, options.force, "--out")?;
    if options.max_points == 0 {
        return Err(Error::content(out, "--max-points must be at least 1"));
    }
    let run = RunFrames::open(dir, options.input.as_deref())?;
    let Drawn {
        lo,
        hi,
        first_mesh,
        frames,
    } = Drawn::read(&run, options.max_points, on_frame)?;
    let up = match options.up {
        Some(a) => a,
        None => up_axis(&run.input, &frames[0].1, first_mesh),
    };
    // The drawn points' spacing, which sets their size on screen.
    let pitch = protseg_model::pitch(&frames[0].1).unwrap_or(0.0);
    let span: Vec<f64> = (0..3).map(|a| (hi[a] - lo[a]).max(1e-12)).collect();
    let (encoded, counts) = encode(&run, &frames, &lo, &span);
    let colours: BTreeMap<String, [u8; 3]> = counts
        .keys()
        .map(|&l| (l.to_string(), palette::colour(l)))
        .collect();
    let events: Value = match read_file(&dir.join(EVENTS)) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map_err(|e| Error::content(&dir.join(EVENTS), e.to_string()))?,
        Err(_) => json!([]),
    };
    let trajectories: BTreeMap<String, Vec<(usize, [f64; 3])>> =
        read_trajectories(&dir.join(TRAJECTORIES))?
            .into_iter()
            .map(|(id, path)| (id.to_string(), path))
            .collect();
    let models = if dir.join(MODEL).is_file() {
        Some(read_models(&dir.join(MODEL))?)
    } else {
        None
    };
    // The skeleton of `export --bvh`, drawn where its forward kinematics puts it.
    let skeleton = crate::motion::Motion::of(dir, options.input.as_deref(), &mut |_, _| {})
        .ok()
        .filter(|m| m.skeleton.is_some())
        .map(|m| m.bones());
    let name = std::fs::canonicalize(dir)
        .unwrap_or_else(|_| dir.to_path_buf())
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let data = json!({
        "tool": "protseg",
        "version": protseg_run::VERSION,
        "name": name,
        "up": up,
        "lo": lo,
        "span": span,
        "pitch": pitch,
        "frames": encoded,
        "colours": colours,
        "events": events,
        "trajectories": trajectories,
        "model": models,
        "skeleton": skeleton,
    });
    // Inside a <script> element: no "</" may appear, and "<" is safe as \u003c in JSON.
    let text = data.to_string().replace('<', "\\u003c");
    // The data first: the title marker comes before it in the page, so that a name holding
    // either marker changes nothing else.
    let page = PAGE.replacen("/*PROTSEG_DATA*/", &text, 1).replacen(
        "/*PROTSEG_TITLE*/",
        &html_escape(&name),
        1,
    );
    write_atomic(out, page.as_bytes())?;
    Ok(Written {
        frames: frames.len(),
        points: frames.iter().map(|f| f.1.len()).sum(),
        thinned: frames.iter().filter(|f| f.1.len() < f.0).count(),
        bytes: page.len(),
    })
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_at_most_the_limit_spread_over_the_frame() {
        assert_eq!(thinned(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(thinned(10, 5), vec![0, 2, 4, 6, 8]);
        assert_eq!(thinned(11, 5).len(), 4);
        assert!(thinned(0, 5).is_empty());
    }
}
