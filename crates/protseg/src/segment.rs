//! `protseg segment`: the frame loop. A whole sequence through the pipeline, frame by frame,
//! into a run directory ([`crate::run_dir`]: the labels, trajectories, events, contacts,
//! summary and, with `model`, the stick model of every frame and its ellipsoids).
//!
//! Frames are streamed: one frame is in memory at a time, taken in the order of its
//! coordinates ([`protseg_graph::canonical_order`], once, here) and its labels written back in
//! the file's order; the method ([`crate::method::FrameSegmenter`]) carries only its state.
//! After each frame a journal line is appended and `progress.json` (the method's
//! [`crate::method::Snapshot`]) is replaced atomically, so an interrupted run can be continued
//! with `resume`; the final files are written at the end.

use crate::config::Plan;
use crate::method::{FrameSegmenter, Seconds, segmenter_in_given_order};
use crate::run_dir::{
    FrameEvent, FrameLines, FrameModel, FrameSummary, InputFile, JOURNAL, PROGRESS, TrajectoryRow,
    append_line, finish, json_bytes, read_journal, remove_if_there, remove_leftovers, start,
};
use protseg_graph::Geometry;
use protseg_model::Model;
use protseg_track::Contacts;
use protseg_voxel::frame::{Frame, ReadOptions};
use protseg_voxel::mesh::Fill;
use protseg_voxel::sequence::Sequence;
use protseg_voxel::{npy, palette, write, write_atomic};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use protseg_run::Error;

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

/// Segments the sequence at `input` into `out`; `on_frame(done, total, summary)` is called
/// after each frame. With `resume`, continues the run that `out/progress.json` records.
pub fn segment(
    input: &Path,
    out: &Path,
    plan: &Plan,
    resume: bool,
    on_frame: &mut dyn FnMut(usize, usize, &FrameSummary),
) -> Result<Outcome, Error> {
    refuse_a_run_folder(input)?;
    let sequence = Sequence::open(input)?;
    if sequence.is_empty() {
        return Err(Error::Usage(format!(
            "{}: no frame files found",
            input.display()
        )));
    }
    check_frames(&sequence, plan)?;
    // Absolute, so that `protseg render` finds the frames from anywhere.
    let input = std::fs::canonicalize(input).unwrap_or_else(|_| input.to_path_buf());
    run(&sequence, input, out, plan, resume, on_frame)
}

/// Refuses the output folder of a run given as the input, naming the frames it was made from.
fn refuse_a_run_folder(input: &Path) -> Result<(), Error> {
    let summary = input.join(crate::run_dir::SUMMARY);
    if !(input.join("labels").is_dir() && (summary.is_file() || input.join(PROGRESS).is_file())) {
        return Ok(());
    }
    let made_from = crate::run_dir::Summary::read(input)
        .map(|s| format!(" (it was made from {})", s.input.display()))
        .unwrap_or_default();
    Err(Error::Usage(format!(
        "{}: is the output folder of `protseg segment`{made_from}, not frames: give the frames, a fixture folder or a manifest.json",
        input.display()
    )))
}

/// Every frame parsed (a mesh without voxelising it) before the first one runs, so that a
/// malformed file stops the run before it writes anything; `--voxel-size` checked against
/// what the frames hold; and a sequence of point frames all too small to segment refused
/// (a small frame among larger ones fails alone, as any frame the method cannot segment).
fn check_frames(sequence: &Sequence, plan: &Plan) -> Result<(), Error> {
    use protseg_voxel::frame::{Contents, read_contents};
    let config = plan.config();
    let mut largest = Some(0);
    for (index, path) in sequence.paths.iter().enumerate() {
        let contents = read_contents(path, &ReadOptions::default())?;
        let is_mesh = matches!(contents, Contents::Mesh(..));
        if index == 0 {
            check_voxel_size(path, config.voxel_size, is_mesh)?;
        }
        match contents {
            Contents::Frame(frame) => largest = largest.map(|n: usize| n.max(frame.points.len())),
            Contents::Mesh(..) if config.voxel_size.is_none() => {
                return Err(Error::Usage(format!(
                    "{}: a mesh is voxelised on reading: give its voxel size (--voxel-size, in the mesh's units)",
                    path.display()
                )));
            }
            Contents::Mesh(..) => largest = None,
        }
    }
    match largest {
        Some(points) => check_size(points, plan, "every frame has at most"),
        None => Ok(()),
    }
}

/// Refuses `points` when no frame of that size can be segmented with the plan's neighbours
/// and dimensions; `what` says whose size it is ("the frame has").
pub fn check_size(points: usize, plan: &Plan, what: &str) -> Result<(), Error> {
    let lle = &plan.config().lle;
    let dims = lle.selection().into_iter().max().unwrap_or(1);
    // The embedding needs more neighbours than dimensions (docs/method.md 1), and a point
    // more points than neighbours.
    let fewest = dims + 2;
    if points < fewest {
        return Err(Error::Usage(format!(
            "{what} {points} points, too few to segment: an embedding of {dims} dimensions needs at least {fewest} (and a body, some thousands)"
        )));
    }
    if let Some(k) = lle.neighbors.fixed().filter(|&k| points <= k) {
        return Err(Error::Usage(format!(
            "{what} {points} points, too few for {k} neighbours each (at least {} are needed): lower the neighbours (--neighbors, at most {}), or give larger frames",
            k + 1,
            points - 1
        )));
    }
    Ok(())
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
        PathBuf::from(crate::run_dir::IN_MEMORY),
        out,
        plan,
        false,
        on_frame,
    )
}

/// The run itself, on any [`Source`].
///
/// A run that segments no frame leaves nothing behind: a frame that cannot be read on frame
/// 0, or every frame failing, removes what it wrote (and `out` itself when the run made it).
/// A frame that cannot be read later stops the run, and the error says which frames were
/// kept and how to continue.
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
    let made_out = !out.exists();
    let mut progress = start(input, out, config, resume, source.files()?)?;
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
    let mut method = segmenter_in_given_order(plan, progress.snapshot.clone());
    let total = source.len();
    let mut failed_on_input = true;
    for index in resumed_from..total {
        let step = segment_frame(
            source,
            index,
            &read_options,
            method.as_mut(),
            &mut progress.contacts,
            out,
            config.model,
        );
        let (lines, failure) = match step {
            Ok(done) => done,
            Err(e) => return Err(stopped(e, source, index, progress.done, out, made_out)),
        };
        failed_on_input &= failure.is_none_or(|f| f.is_input());
        on_frame(index + 1, total, &lines.summary);
        append_line(&out.join(JOURNAL), &lines)?;
        progress.done = index + 1;
        progress.snapshot = method.snapshot();
        let path = out.join(PROGRESS);
        write_atomic(&path, &json_bytes(&progress, &path)?)?;
    }
    let (lines, _) = read_journal(&out.join(JOURNAL), progress.done)?;
    let frames: Vec<FrameSummary> = lines.iter().map(|l| l.summary.clone()).collect();
    let first_failure = frames
        .iter()
        .all(|f| f.error.is_some())
        .then(|| frames[0].error.clone())
        .flatten();
    if let (Some(first), 0) = (&first_failure, resumed_from) {
        discard(out, made_out)?;
        return Err(Error::AllFailed {
            first: first.clone(),
            input: failed_on_input,
            left: format!("nothing was kept in {}", out.display()),
        });
    }
    finish(out, &progress, &lines)?;
    if let Some(first) = first_failure {
        return Err(Error::AllFailed {
            first,
            input: failed_on_input,
            left: format!("the failed run is in {}", out.display()),
        });
    }
    Ok(Outcome {
        events: lines.into_iter().flat_map(|l| l.events).collect(),
        frames,
        resumed_from,
    })
}

/// The error of a run stopped at frame `index` by `e` (a frame that could not be read or
/// written), with `done` frames finished: with none, what the run wrote is removed; with
/// some, the error says what is kept and how to go on.
fn stopped(
    e: Error,
    source: &dyn Source,
    index: usize,
    done: usize,
    out: &Path,
    made_out: bool,
) -> Error {
    let left = if done == 0 {
        match discard(out, made_out) {
            Ok(()) => format!(
                "no frame was segmented, and nothing was kept in {}",
                out.display()
            ),
            Err(d) => format!("no frame was segmented, and {d}"),
        }
    } else {
        format!(
            "the run stopped at frame {} of {}: frames {} to {} are kept in {}, and `protseg segment` with the same input, options and --resume continues from frame {} once the cause is mended",
            index + 1,
            source.len(),
            source.stem(0),
            source.stem(done - 1),
            out.display(),
            source.stem(index)
        )
    };
    Error::Stopped {
        source: Box::new(e),
        left,
    }
}

/// Removes what a run that kept no frame wrote into `out`, and `out` itself if the run made
/// it and it is left empty.
fn discard(out: &Path, made_out: bool) -> Result<(), Error> {
    crate::run_dir::clear(out)?;
    for dir in [out.join("labels"), out.join("ellipsoids")] {
        // Only empty: a folder holding anything else stays.
        let _ = std::fs::remove_dir(dir);
    }
    if made_out {
        let _ = std::fs::remove_dir(out);
    }
    Ok(())
}

/// Frame `index` of `source` read, segmented by `method` and its labels written into `out`
/// (with its stick model when the configuration asks for one): its lines of the final files.
/// A frame the method fails on is labelled `-1` and its error recorded; a frame that cannot be
/// read or written stops the run.
fn segment_frame(
    source: &dyn Source,
    index: usize,
    read_options: &ReadOptions,
    method: &mut dyn FrameSegmenter,
    contacts: &mut Contacts,
    out: &Path,
    with_model: bool,
) -> Result<(FrameLines, Option<crate::method::Error>), Error> {
    let stem = source.stem(index).to_string();
    let clock = Instant::now();
    let mut frame = source.read(index, read_options)?;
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
        stem: stem.clone(),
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
    let mut failure = None;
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
            let _ = contacts.observe(index, &geometry, &labels);
            labels
        }
        Err(e) => {
            summary.error = Some(e.to_string());
            failure = Some(e);
            vec![-1; frame.points.len()]
        }
    };
    let clock = Instant::now();
    let written = order
        .as_ref()
        .map(|order| crate::method::in_input_order(order, &labels));
    let path = out.join("labels").join(format!("{stem}.npy"));
    npy::write_labels(&path, written.as_deref().unwrap_or(&labels))?;
    if with_model {
        let m = frame_model(index, &stem, &geometry, &labels, summary.error.is_some());
        if m.error.is_none() {
            write_ellipsoids(&out.join("ellipsoids"), &stem, &m.model)?;
        }
        model = Some(m);
    }
    seconds.write = clock.elapsed().as_secs_f64();
    summary.seconds = seconds;
    let lines = FrameLines {
        summary,
        trajectories,
        events,
        model,
    };
    Ok((lines, failure))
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
        stem: stem.to_string(),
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
