//! `protseg segment`: a whole sequence through the pipeline, frame by frame, with the outputs
//! of the file contracts (`labels/<stem>.npy`, `trajectories.csv`, `events.json`,
//! `summary.json`), the contacts between parts (`contacts.json`, [`protseg_track::contacts`]),
//! and with `model` the stick model of every frame (`model.json`, and the
//! ellipsoids as meshes in `ellipsoids/<stem>.obj` and `.ply`).
//!
//! Frames are streamed: one frame is in memory at a time, and the method
//! ([`crate::method::FrameSegmenter`]) carries only the live clusters. After each frame
//! `progress.json` (the method's [`crate::method::Snapshot`] and what the final
//! files will hold) is replaced atomically, so an interrupted run can be continued with
//! `resume`; the final files are written at the end, each atomically, and `progress.json` is
//! then removed: a directory with `summary.json` holds a finished run.

use crate::config::{Config, Plan};
use crate::method::{Seconds, Snapshot, segmenter};
use protseg_graph::Geometry;
use protseg_model::Model;
use protseg_track::{Contacts, Event, Warning};
use protseg_voxel::frame::{Frame, ReadOptions};
use protseg_voxel::mesh::Fill;
use protseg_voxel::sequence::Sequence;
use protseg_voxel::{npy, palette, write, write_atomic};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What can go wrong with a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Unusable options or an output directory that holds something else.
    #[error("{0}")]
    Usage(String),
    /// A configuration the checks refuse.
    #[error(transparent)]
    Config(#[from] crate::config::Error),
    /// A file could not be read or written.
    #[error(transparent)]
    Voxel(#[from] protseg_voxel::Error),
    /// Every frame failed.
    #[error("no frame could be segmented; the first failure: {0}")]
    AllFailed(String),
}

/// One frame's line of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameSummary {
    /// Position in the sequence.
    pub index: usize,
    /// File stem.
    pub frame: String,
    /// Input voxels.
    pub voxels: usize,
    /// Voxels segmented: all of them, or the grid sub-sample of `max-points` (each voxel
    /// then takes the label of its cell's sampled voxel).
    #[serde(default)]
    pub sampled: usize,
    /// Clusters.
    pub clusters: usize,
    /// Voxels labelled `-1`.
    pub unassigned: usize,
    /// Tips found.
    pub tips: usize,
    /// Neighbourhood size used.
    pub k: usize,
    /// Connected components of the neighbourhood graph.
    pub components: usize,
    /// Seconds per stage.
    pub seconds: Seconds,
    /// Why the frame failed (its labels are then all `-1` and the next frame is seeded from
    /// the last good one).
    pub error: Option<String>,
    /// What fell back to something else on this frame (stage, what happened, what was done
    /// instead).
    #[serde(default)]
    pub warnings: Vec<Warning>,
}

/// One row of `trajectories.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRow {
    /// Frame index.
    pub frame: usize,
    /// Cluster id.
    pub cluster: u32,
    /// Mean of the cluster's voxels.
    pub centroid: [f64; 3],
    /// Its voxels.
    pub voxels: usize,
}

/// Reads a run's `trajectories.csv` (`frame,cluster,x,y,z,voxels`).
pub fn read_trajectories(path: &Path) -> Result<Vec<TrajectoryRow>, protseg_voxel::Error> {
    use protseg_voxel::Error as E;
    let text = String::from_utf8(protseg_voxel::read_file(path)?)
        .map_err(|_| E::content(path, "not UTF-8 text"))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let bad = || {
            E::content(
                path,
                format!("line {}: expected frame,cluster,x,y,z,voxels", n + 1),
            )
        };
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 {
            return Err(bad());
        }
        let mut centroid = [0.0; 3];
        for (c, text) in centroid.iter_mut().zip(&f[2..5]) {
            *c = text.parse().map_err(|_| bad())?;
        }
        rows.push(TrajectoryRow {
            frame: f[0].parse().map_err(|_| bad())?,
            cluster: f[1].parse().map_err(|_| bad())?,
            centroid,
            voxels: f[5].parse().map_err(|_| bad())?,
        });
    }
    Ok(rows)
}

/// An event with its frame, as written to `events.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameEvent {
    /// Frame index.
    pub frame: usize,
    /// The event.
    #[serde(flatten)]
    pub event: Event,
}

/// One frame of `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameModel {
    /// Frame index.
    pub index: usize,
    /// File stem.
    pub frame: String,
    /// The voxel edge the contacts were found with (the median nearest-neighbour distance).
    pub pitch: Option<f64>,
    /// Parts, joints and contacts.
    #[serde(flatten)]
    pub model: Model,
    /// Why there is no model (a failed frame, or too few voxels).
    pub error: Option<String>,
}

/// The version of the run directory's files (`progress.json`, `summary.json`): raised
/// whenever what they hold changes, so that a run directory of another version is refused
/// with a clear error rather than misread. Version 1 files carry no `format` key.
pub const FORMAT: u64 = 5;

/// A frame file as a run read it: `--resume` checks that the input is still these files.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The frame's stem.
    pub frame: String,
    /// Its size in bytes.
    pub bytes: u64,
    /// The FNV-1a hash of its bytes, in hexadecimal ([`protseg_voxel::fingerprint`]).
    pub fnv1a: String,
}

/// Where a run's frames come from: files ([`Sequence`]) or points in memory (`Points`).
trait Source {
    /// Frames.
    fn len(&self) -> usize;
    /// The name of frame `index`, which names its outputs.
    fn stem(&self, index: usize) -> &str;
    /// Frame `index`.
    fn read(&self, index: usize, options: &ReadOptions) -> Result<Frame, protseg_voxel::Error>;
    /// Every frame's size and hash, which `resume` checks.
    fn files(&self) -> Result<Vec<InputFile>, Error>;
}

impl Source for Sequence {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn stem(&self, index: usize) -> &str {
        &self.stems[index]
    }

    fn read(&self, index: usize, options: &ReadOptions) -> Result<Frame, protseg_voxel::Error> {
        Sequence::read(self, index, options)
    }

    fn files(&self) -> Result<Vec<InputFile>, Error> {
        self.paths
            .iter()
            .zip(&self.stems)
            .map(|(path, stem)| {
                let (bytes, hash) = protseg_voxel::fingerprint(path)?;
                Ok(InputFile {
                    frame: stem.clone(),
                    bytes,
                    fnv1a: format!("{hash:016x}"),
                })
            })
            .collect()
    }
}

/// Frames given as points in memory (the Python package's arrays): frame `i` is named
/// `{i:04}`; its "file" is its coordinates as little-endian `f64`s.
struct Points<'a> {
    frames: &'a [&'a [[f64; 3]]],
    stems: Vec<String>,
}

impl<'a> Points<'a> {
    /// The frames, in order.
    fn new(frames: &'a [&'a [[f64; 3]]]) -> Self {
        let width = frames.len().saturating_sub(1).to_string().len().max(4);
        Points {
            frames,
            stems: (0..frames.len()).map(|i| format!("{i:0width$}")).collect(),
        }
    }
}

impl Source for Points<'_> {
    fn len(&self) -> usize {
        self.frames.len()
    }

    fn stem(&self, index: usize) -> &str {
        &self.stems[index]
    }

    fn read(&self, index: usize, _: &ReadOptions) -> Result<Frame, protseg_voxel::Error> {
        let points = self.frames[index].to_vec();
        Ok(Frame {
            integer: points.iter().flatten().all(|c| c.fract() == 0.0),
            points,
            format: protseg_voxel::frame::Format::NpyPoints,
            grid: None,
            mesh: None,
        })
    }

    fn files(&self) -> Result<Vec<InputFile>, Error> {
        Ok(self
            .frames
            .iter()
            .zip(&self.stems)
            .map(|(points, stem)| {
                let hash = points
                    .iter()
                    .flatten()
                    .fold(protseg_voxel::FNV1A_START, |h, c| {
                        protseg_voxel::fnv1a(h, &c.to_le_bytes())
                    });
                InputFile {
                    frame: stem.clone(),
                    bytes: (points.len() * 24) as u64,
                    fnv1a: format!("{hash:016x}"),
                }
            })
            .collect())
    }
}

/// What `progress.json` holds: enough to continue an interrupted run. Its size does not grow
/// with the frames done: their lines of the final files are in [`JOURNAL`], one line each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Progress {
    /// [`FORMAT`].
    format: u64,
    /// The effective configuration.
    config: Config,
    /// The input, absolute when it could be made so.
    input: PathBuf,
    /// The frame files of the whole sequence, in order.
    files: Vec<InputFile>,
    /// What the next frame starts from.
    snapshot: Snapshot,
    /// Frames done: the first `done` lines of [`JOURNAL`] are theirs.
    done: usize,
    /// The contacts between parts so far (`contacts.json`).
    contacts: Contacts,
}

/// One frame's lines of the final files (its summary, trajectories, events and model), one
/// line of [`JOURNAL`], appended once the frame is done.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrameLines {
    summary: FrameSummary,
    trajectories: Vec<TrajectoryRow>,
    events: Vec<FrameEvent>,
    model: Option<FrameModel>,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Per frame.
    pub frames: Vec<FrameSummary>,
    /// Events.
    pub events: Vec<FrameEvent>,
    /// Frames skipped because a previous run had finished them.
    pub resumed_from: usize,
}

const PROGRESS: &str = "progress.json";
/// The frames done by an unfinished run, a JSON line each ([`FrameLines`]).
const JOURNAL: &str = "progress-frames.jsonl";
const SUMMARY: &str = "summary.json";
/// The contacts between parts, in a run's directory.
pub const CONTACTS: &str = "contacts.json";
/// The stick models' file in a run's directory.
pub const MODEL: &str = "model.json";

fn json_bytes<T: Serialize>(value: &T, path: &Path) -> Result<Vec<u8>, Error> {
    let mut bytes = serde_json::to_vec_pretty(value)
        .map_err(|e| protseg_voxel::Error::content(path, e.to_string()))?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Segments the sequence at `input` into `out`; `on_frame(done, total, summary)` is called
/// after each frame. With `resume`, continues the run that `out/progress.json` records.
pub fn segment(
    input: &Path,
    out: &Path,
    plan: &Plan,
    resume: bool,
    on_frame: &mut dyn FnMut(usize, usize, &FrameSummary),
) -> Result<Outcome, Error> {
    let config = plan.config();
    let sequence = Sequence::open(input)?;
    if sequence.is_empty() {
        return Err(Error::Usage(format!(
            "{}: no frame files found",
            input.display()
        )));
    }
    if config.voxel_size.is_some() {
        // Parsed without a voxel size, a mesh is not voxelised: the check costs a parse.
        let first = &sequence.paths[0];
        let contents = protseg_voxel::frame::read_contents(first, &ReadOptions::default())?;
        let is_mesh = matches!(contents, protseg_voxel::frame::Contents::Mesh(..));
        check_voxel_size(first, config.voxel_size, is_mesh)?;
    }
    // Absolute, so that `protseg render` finds the frames from anywhere.
    let input = std::fs::canonicalize(input).unwrap_or_else(|_| input.to_path_buf());
    run(&sequence, input, out, plan, resume, on_frame)
}

/// Segments frames given as points (`frames[i]` is frame `i`, named `{i:04}`) into `out`, as
/// [`segment`] does files; the run's recorded input is `"(points in memory)"`, so `render`,
/// `view` and `export` of it need the frames given again as files.
pub fn segment_points(
    frames: &[&[[f64; 3]]],
    out: &Path,
    plan: &Plan,
    on_frame: &mut dyn FnMut(usize, usize, &FrameSummary),
) -> Result<Outcome, Error> {
    if frames.is_empty() {
        return Err(Error::Usage("no frames given".into()));
    }
    if plan.config().voxel_size.is_some() {
        return Err(Error::Usage(
            "voxel-size is for meshes, and points are used as they are: drop it".into(),
        ));
    }
    let source = Points::new(frames);
    run(
        &source,
        PathBuf::from(IN_MEMORY),
        out,
        plan,
        false,
        on_frame,
    )
}

/// The recorded input of a run on points in memory.
pub const IN_MEMORY: &str = "(points in memory)";

/// The run itself, on any [`Source`].
fn run(
    source: &dyn Source,
    input: PathBuf,
    out: &Path,
    plan: &Plan,
    resume: bool,
    on_frame: &mut dyn FnMut(usize, usize, &FrameSummary),
) -> Result<Outcome, Error> {
    let config = plan.config();
    let read_options = ReadOptions {
        voxel_size: config.voxel_size,
        fill: Fill::Solid,
    };
    let mut progress = start(input, out, config, resume, source)?;
    let resumed_from = progress.done;
    std::fs::create_dir_all(out.join("labels")).map_err(|e| protseg_voxel::Error::write(out, e))?;
    if progress.done == 0 {
        // A new run: the record before any journal line, so that no journal line can exist
        // without a record that counts it; a journal or temporary files left by a run killed
        // before its first record are its own, and go.
        remove_leftovers(out)?;
        remove_if_there(&out.join(JOURNAL))?;
        let path = out.join(PROGRESS);
        write_atomic(&path, &json_bytes(&progress, &path)?)?;
    }
    let mut method = segmenter(plan, progress.snapshot.clone());
    let total = source.len();
    for index in resumed_from..total {
        let stem = source.stem(index).to_string();
        let clock = Instant::now();
        let mut frame = source.read(index, &read_options)?;
        // Segmented in the order of its coordinates, so that the labels follow the voxels
        // whatever order the file lists them in; written back in the file's order.
        let order = protseg_graph::canonical_order(&frame.points);
        if let Some(order) = &order {
            frame.points = order.iter().map(|&i| frame.points[i]).collect();
        }
        let mut seconds = Seconds {
            read: clock.elapsed().as_secs_f64(),
            ..Seconds::default()
        };
        let mut summary = FrameSummary {
            index,
            frame: stem.clone(),
            voxels: frame.points.len(),
            sampled: 0,
            clusters: 0,
            unassigned: frame.points.len(),
            tips: 0,
            k: 0,
            components: 0,
            seconds,
            error: None,
            warnings: Vec::new(),
        };
        let geometry = Geometry::new(&frame.points);
        let (mut events, mut trajectories, mut model) = (Vec::new(), Vec::new(), None);
        let labels = method.step(&geometry).map(|r| {
            seconds = Seconds {
                read: seconds.read,
                ..r.seconds
            };
            summary.tips = r.tips;
            summary.k = r.k;
            summary.sampled = r.sampled;
            summary.components = r.components;
            summary.warnings = r.warnings;
            events.extend(r.events.into_iter().map(|event| FrameEvent {
                frame: index,
                event,
            }));
            r.labels
        });
        let labels = match labels {
            Ok(labels) => {
                let clusters = protseg_graph::label_means(&frame.points, &labels);
                summary.clusters = clusters.len();
                summary.unassigned = labels.iter().filter(|&&l| l < 0).count();
                trajectories.extend(clusters.into_iter().map(|(cluster, centroid, voxels)| {
                    TrajectoryRow {
                        frame: index,
                        cluster,
                        centroid,
                        voxels,
                    }
                }));
                // A frame too small for its touching voxels has no contact to report.
                let _ = progress.contacts.observe(index, &geometry, &labels);
                labels
            }
            Err(e) => {
                summary.error = Some(e);
                vec![-1; frame.points.len()]
            }
        };
        let clock = Instant::now();
        let written = order
            .as_ref()
            .map(|order| crate::method::in_input_order(order, &labels));
        let path = out.join("labels").join(format!("{stem}.npy"));
        npy::write_labels(&path, written.as_deref().unwrap_or(&labels))?;
        if config.model {
            let m = frame_model(index, &stem, &geometry, &labels, summary.error.is_some());
            if m.error.is_none() {
                write_ellipsoids(&out.join("ellipsoids"), &stem, &m.model)?;
            }
            model = Some(m);
        }
        seconds.write = clock.elapsed().as_secs_f64();
        summary.seconds = seconds;
        on_frame(index + 1, total, &summary);
        // The frame's lines first, then the record that counts them: a run killed between the
        // two has one line too many, which the resume drops.
        let lines = FrameLines {
            summary,
            trajectories,
            events,
            model,
        };
        append_line(&out.join(JOURNAL), &lines)?;
        progress.done = index + 1;
        progress.snapshot = method.snapshot();
        let path = out.join(PROGRESS);
        write_atomic(&path, &json_bytes(&progress, &path)?)?;
    }
    let (lines, _) = read_journal(&out.join(JOURNAL), progress.done)?;
    finish(out, &progress, &lines)?;
    let frames: Vec<FrameSummary> = lines.iter().map(|l| l.summary.clone()).collect();
    if let Some(first) = frames
        .iter()
        .all(|f| f.error.is_some())
        .then(|| frames[0].error.clone())
        .flatten()
    {
        return Err(Error::AllFailed(first));
    }
    Ok(Outcome {
        events: lines.into_iter().flat_map(|l| l.events).collect(),
        frames,
        resumed_from,
    })
}

/// Refuses `--voxel-size` for a frame of points: only meshes are voxelised.
pub fn check_voxel_size(path: &Path, voxel_size: Option<f64>, is_mesh: bool) -> Result<(), Error> {
    match voxel_size {
        Some(size) if !is_mesh => Err(Error::Usage(format!(
            "{}: holds points, which are used as they are; --voxel-size {size} is for meshes (.obj, .off, a .ply with faces), which are voxelised at that size: drop --voxel-size",
            path.display()
        ))),
        _ => Ok(()),
    }
}

/// Whether `name` is one of the entries a run writes in its folder (a previous run's, which
/// [`segment`] refuses unless resumed, and [`clear`] removes).
pub fn is_run_entry(name: &str) -> bool {
    RUN_FILES.contains(&name)
        || ["labels", "ellipsoids"].contains(&name)
        || protseg_voxel::is_atomic_leftover(name)
}

/// The files a run writes directly in its folder.
const RUN_FILES: [&str; 7] = [
    PROGRESS,
    JOURNAL,
    SUMMARY,
    CONTACTS,
    MODEL,
    "trajectories.csv",
    "events.json",
];

/// Removes what a previous run left in `out` (its labels, tables, record and stick models),
/// and nothing else: for a run started over with `--force`.
pub fn clear(out: &Path) -> Result<(), Error> {
    for name in RUN_FILES {
        remove_if_there(&out.join(name))?;
    }
    for (folder, extensions) in [
        ("labels", &["npy"][..]),
        ("ellipsoids", &["obj", "ply"][..]),
    ] {
        remove_files_where(&out.join(folder), &|path| {
            path.extension()
                .is_some_and(|e| extensions.iter().any(|x| e == *x))
        })?;
    }
    remove_leftovers(out)
}

/// Removes the files directly in `dir` (if it exists) whose path `remove` accepts.
fn remove_files_where(dir: &Path, remove: &dyn Fn(&Path) -> bool) -> Result<(), Error> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_file() && remove(&path) {
            std::fs::remove_file(&path).map_err(|e| protseg_voxel::Error::write(&path, e))?;
        }
    }
    Ok(())
}

/// Removes the file at `path` if there is one.
fn remove_if_there(path: &Path) -> Result<(), Error> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(protseg_voxel::Error::write(path, e).into())
        }
        _ => Ok(()),
    }
}

/// Appends a frame's lines to the journal at `path`.
fn append_line(path: &Path, lines: &FrameLines) -> Result<(), Error> {
    use std::io::Write;
    let mut text = serde_json::to_vec(lines)
        .map_err(|e| protseg_voxel::Error::content(path, e.to_string()))?;
    text.push(b'\n');
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .and_then(|mut f| f.write_all(&text))
        .map_err(|e| protseg_voxel::Error::write(path, e))?;
    Ok(())
}

/// The first `done` lines of the journal at `path`, and the bytes they take (a line after
/// them, whole or cut short, is a frame the run was killed in).
fn read_journal(path: &Path, done: usize) -> Result<(Vec<FrameLines>, u64), Error> {
    if done == 0 {
        return Ok((Vec::new(), 0));
    }
    let damaged = |found: usize| {
        Error::Usage(format!(
            "{}: {found} frames, but {PROGRESS} records {done}: the run directory is damaged; segment again into a new --out",
            path.display()
        ))
    };
    if !path.exists() {
        return Err(damaged(0));
    }
    let bytes = protseg_voxel::read_file(path)?;
    let mut lines = Vec::with_capacity(done);
    let mut end = 0;
    for line in bytes.split_inclusive(|&b| b == b'\n') {
        if lines.len() == done || !line.ends_with(b"\n") {
            break;
        }
        let parsed = serde_json::from_slice(line).map_err(|e| {
            protseg_voxel::Error::content(path, format!("line {}: {e}", lines.len() + 1))
        })?;
        lines.push(parsed);
        end += line.len();
    }
    if lines.len() < done {
        return Err(damaged(lines.len()));
    }
    Ok((lines, end as u64))
}

/// The stick model of a frame (empty, with the reason, when there is none).
fn frame_model(
    index: usize,
    stem: &str,
    frame: &Geometry,
    labels: &[i32],
    failed: bool,
) -> FrameModel {
    let mut out = FrameModel {
        index,
        frame: stem.to_string(),
        pitch: None,
        model: Model::default(),
        error: failed.then(|| "the frame was not segmented".to_string()),
    };
    if failed {
        return out;
    }
    out.pitch = frame.spacing().ok();
    let recovered = Model::recover_in(frame, labels);
    match recovered {
        Ok(model) => out.model = model,
        Err(e) => out.error = Some(e.to_string()),
    }
    out
}

/// Writes a frame's ellipsoids as `DIR/<stem>.obj` and `DIR/<stem>.ply`, one object per
/// cluster (`cluster_<id>`) in the cluster's palette colour.
fn write_ellipsoids(dir: &Path, stem: &str, model: &Model) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| protseg_voxel::Error::write(dir, e))?;
    let meshes: Vec<_> = model
        .parts
        .iter()
        .map(|p| {
            (
                format!("cluster_{}", p.id),
                palette::colour(p.id as i32),
                p.ellipsoid.mesh(2),
            )
        })
        .collect();
    write::meshes_obj(&dir.join(format!("{stem}.obj")), &meshes)?;
    write::meshes_ply(&dir.join(format!("{stem}.ply")), &meshes)?;
    Ok(())
}

/// The progress to continue from: empty for a new run (refusing a directory that holds
/// another run), or the recorded one with `resume`.
fn start(
    input: PathBuf,
    out: &Path,
    config: &Config,
    resume: bool,
    source: &dyn Source,
) -> Result<Progress, Error> {
    let progress_path = out.join(PROGRESS);
    let fresh = Progress {
        format: FORMAT,
        config: config.clone(),
        input,
        files: source.files()?,
        snapshot: Snapshot::default(),
        done: 0,
        contacts: Contacts::default(),
    };
    let previous = out.join(SUMMARY).exists() || progress_path.exists();
    if out.join(SUMMARY).exists() {
        // A finished run killed between removing its record and its journal.
        remove_if_there(&out.join(JOURNAL))?;
    }
    if !resume {
        if previous {
            return Err(Error::Usage(format!(
                "{} holds a previous run: pass --resume to continue it, --force to replace it, or choose another --out",
                out.display()
            )));
        }
        return Ok(fresh);
    }
    if !progress_path.exists() {
        if out.join(SUMMARY).exists() {
            return Err(Error::Usage(format!(
                "{}: the run there is finished (summary.json); nothing to resume",
                out.display()
            )));
        }
        return Ok(fresh);
    }
    let bytes = protseg_voxel::read_file(&progress_path)?;
    let value: serde_json::Value = serde_json::from_slice(&bytes)
        .map_err(|e| protseg_voxel::Error::content(&progress_path, e.to_string()))?;
    check_format(&progress_path, &value)?;
    let saved: Progress = serde_json::from_value(value)
        .map_err(|e| protseg_voxel::Error::content(&progress_path, e.to_string()))?;
    if saved.config != *config {
        return Err(Error::Usage(format!(
            "{}: the run was started with other options ({}): pass the same options, or segment into a new --out",
            progress_path.display(),
            config_differences(&saved.config, config).join(", ")
        )));
    }
    if let Some(what) = input_difference(&saved.files, &fresh.files) {
        return Err(Error::Usage(format!(
            "{}: the run was started on another input ({} then, {} now): {what}; resume with the same frames, or segment into a new --out",
            progress_path.display(),
            saved.input.display(),
            fresh.input.display()
        )));
    }
    remove_leftovers(out)?;
    // The same frames, perhaps moved: `protseg render` reads them from where they are now.
    let mut saved = saved;
    saved.input = fresh.input;
    // Drop the line of a frame the run was killed in after writing it.
    let journal = out.join(JOURNAL);
    let (_, end) = read_journal(&journal, saved.done)?;
    if journal.exists() {
        std::fs::OpenOptions::new()
            .write(true)
            .open(&journal)
            .and_then(|f| f.set_len(end))
            .map_err(|e| protseg_voxel::Error::write(&journal, e))?;
    }
    Ok(saved)
}

/// The options that differ between the recorded configuration and the given one, as
/// `key = recorded, now given`.
fn config_differences(saved: &Config, given: &Config) -> Vec<String> {
    let table = |c: &Config| {
        serde_json::to_value(c)
            .ok()
            .and_then(|v| v.as_object().cloned())
            .unwrap_or_default()
    };
    let (before, now) = (table(saved), table(given));
    let mut keys: Vec<&String> = before.keys().chain(now.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| before.get(*k) != now.get(*k))
        .map(|k| {
            let show = |v: Option<&serde_json::Value>| v.map_or("unset".into(), |v| v.to_string());
            format!(
                "{k} = {} then, {} now",
                show(before.get(k)),
                show(now.get(k))
            )
        })
        .collect()
}

/// What differs between the frame files a run read and those it is given now, if anything.
fn input_difference(saved: &[InputFile], now: &[InputFile]) -> Option<String> {
    if saved.len() != now.len() {
        return Some(format!("{} frames then, {} now", saved.len(), now.len()));
    }
    let (a, b) = saved.iter().zip(now).find(|(a, b)| a != b)?;
    Some(if a.frame != b.frame {
        format!("frame {} was {}", b.frame, a.frame)
    } else if a.bytes != b.bytes {
        format!("frame {} was {} bytes, is {}", a.frame, a.bytes, b.bytes)
    } else {
        format!("frame {} has other content (same size)", a.frame)
    })
}

/// Removes the temporary files of a run that was killed while writing
/// ([`protseg_voxel::is_atomic_leftover`]) from `out` and its per-frame folders.
fn remove_leftovers(out: &Path) -> Result<(), Error> {
    for dir in [
        out.to_path_buf(),
        out.join("labels"),
        out.join("ellipsoids"),
    ] {
        remove_files_where(&dir, &|path| {
            path.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(protseg_voxel::is_atomic_leftover)
        })?;
    }
    Ok(())
}

/// Refuses a `progress.json` of another format, saying what to do.
fn check_format(path: &Path, value: &serde_json::Value) -> Result<(), Error> {
    let format = value["format"].as_u64().unwrap_or(1);
    if format == FORMAT {
        return Ok(());
    }
    Err(Error::Usage(format!(
        "{}: an interrupted run of run directory format {format}; this protseg resumes format {FORMAT} only: \
         finish it with the protseg that started it, or segment again into a new --out",
        path.display()
    )))
}

/// What `summary.json` records of a finished run that later commands need.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The input the run read (absolute when it could be made so).
    pub input: PathBuf,
    /// The voxel size mesh frames were voxelised at.
    pub voxel_size: Option<f64>,
    /// The frame stems, in order.
    pub stems: Vec<String>,
}

/// Reads `DIR/summary.json` of a finished run.
pub fn recorded(dir: &Path) -> Result<Recorded, protseg_voxel::Error> {
    use protseg_voxel::Error as E;
    let path = dir.join(SUMMARY);
    if !path.is_file() {
        return Err(E::content(
            dir,
            "not a finished `protseg segment` run (no summary.json)",
        ));
    }
    let summary: serde_json::Value = serde_json::from_slice(&protseg_voxel::read_file(&path)?)
        .map_err(|e| E::content(&path, e.to_string()))?;
    if summary["format"].as_u64().unwrap_or(1) > FORMAT {
        return Err(E::content(
            &path,
            format!(
                "written by a newer protseg (run directory format {}); this one reads formats 1 to {FORMAT}: update protseg",
                summary["format"]
            ),
        ));
    }
    let input = summary["input"]
        .as_str()
        .ok_or_else(|| E::content(&path, "no \"input\""))?;
    let stems = summary["frames"]
        .as_array()
        .ok_or_else(|| E::content(&path, "no \"frames\""))?
        .iter()
        .map(|f| f["frame"].as_str().map(str::to_string))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| E::content(&path, "a frame without its \"frame\" stem"))?;
    Ok(Recorded {
        input: PathBuf::from(input),
        voxel_size: summary["parameters"]["config"]["voxel-size"].as_f64(),
        stems,
    })
}

/// Writes the final files from the frames' `lines` and removes the progress record.
fn finish(out: &Path, progress: &Progress, lines: &[FrameLines]) -> Result<(), Error> {
    let frames: Vec<&FrameSummary> = lines.iter().map(|l| &l.summary).collect();
    let events: Vec<&FrameEvent> = lines.iter().flat_map(|l| &l.events).collect();
    let mut csv = String::from("frame,cluster,x,y,z,voxels\n");
    for r in lines.iter().flat_map(|l| &l.trajectories) {
        let [x, y, z] = r.centroid;
        csv += &format!("{},{},{x},{y},{z},{}\n", r.frame, r.cluster, r.voxels);
    }
    write_atomic(&out.join("trajectories.csv"), csv.as_bytes())?;
    let path = out.join("events.json");
    write_atomic(&path, &json_bytes(&events, &path)?)?;
    let contacts = progress.contacts.all();
    let path = out.join(CONTACTS);
    write_atomic(&path, &json_bytes(&contacts, &path)?)?;
    if progress.config.model {
        let path = out.join(MODEL);
        let model = serde_json::json!({
            "tool": "protseg",
            "version": crate::VERSION,
            "frames": lines.iter().filter_map(|l| l.model.as_ref()).collect::<Vec<_>>(),
        });
        write_atomic(&path, &json_bytes(&model, &path)?)?;
    }
    let failed = frames.iter().filter(|f| f.error.is_some()).count();
    let summary = serde_json::json!({
        "tool": "protseg",
        "version": crate::VERSION,
        "format": FORMAT,
        "input": progress.input,
        "files": progress.files,
        "parameters": {
            "config": progress.config,
            "eigenvectors": progress.config.lle.selection(),
            "k": progress.snapshot.tracker.k,
        },
        "frames": frames,
        "failed_frames": failed,
        "warnings": frames.iter().map(|f| f.warnings.len()).sum::<usize>(),
        "events": events.len(),
        "contacts": contacts.len(),
        "seconds": frames.iter().map(|f| {
            let s = f.seconds;
            s.read + s.segmenting() + s.write
        }).sum::<f64>(),
    });
    let path = out.join(SUMMARY);
    write_atomic(&path, &json_bytes(&summary, &path)?)?;
    // summary.json now says the run is finished; the record goes first, so that a run killed
    // here reads as finished, never as damaged.
    for name in [PROGRESS, JOURNAL] {
        let path = out.join(name);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| protseg_voxel::Error::write(&path, e))?;
        }
    }
    Ok(())
}
