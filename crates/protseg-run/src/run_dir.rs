//! The run directory: its files' schema, written and read by serde, and the journal that makes
//! a run resumable. Every command that reads a run (render, eval, view, export, classify, the
//! Python package, the experiments) reads it through here.
//!
//! A finished run holds `labels/<stem>.npy` (int32 per input voxel, `-1` left out),
//! [`TRAJECTORIES`] ([`TrajectoryRow`]s), [`EVENTS`] ([`FrameEvent`]s), [`CONTACTS`]
//! ([`protseg_track::Contact`]s), [`SUMMARY`] ([`Summary`]) and, with the stick model,
//! [`MODEL`] ([`ModelFile`]) and `ellipsoids/<stem>.obj|.ply`. An unfinished one holds
//! [`PROGRESS`] ([`Progress`]: what the next frame starts from) and [`JOURNAL`] (a
//! [`FrameLines`] per frame done, appended), and no summary.
//!
//! Guarantees: every file but the journal is replaced atomically; a resumed run continues only
//! on the same frames (sizes and FNV-1a hashes, [`InputFile`]) with the same options, and only
//! a run of this [`FORMAT`]; [`Summary::read`] reads formats 1 to [`FORMAT`]. Deliberately
//! segments nothing: the frame loop is the driver's (`protseg::segment`).

use crate::Error;
use crate::config::Config;
use crate::snapshot::{Seconds, Snapshot};
use protseg_model::Model;
use protseg_track::{Contact, Contacts, Event, Warning};
use protseg_voxel::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One frame's line of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameSummary {
    /// Position in the sequence (the `frame` of [`FrameEvent`] and [`TrajectoryRow`]).
    pub index: usize,
    /// File stem, which names its labels file (`"frame"` in the file).
    #[serde(rename = "frame")]
    pub stem: String,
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
    /// File stem (`"frame"` in the file).
    #[serde(rename = "frame")]
    pub stem: String,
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

/// What `progress.json` holds: enough to continue an interrupted run. Its size does not grow
/// with the frames done: their lines of the final files are in [`JOURNAL`], one line each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    /// [`FORMAT`].
    pub format: u64,
    /// The effective configuration.
    pub config: Config,
    /// The input, absolute when it could be made so.
    pub input: PathBuf,
    /// The frame files of the whole sequence, in order.
    pub files: Vec<InputFile>,
    /// What the next frame starts from.
    pub snapshot: Snapshot,
    /// Frames done: the first `done` lines of [`JOURNAL`] are theirs.
    pub done: usize,
    /// The contacts between parts so far (`contacts.json`).
    pub contacts: Contacts,
}

/// One frame's lines of the final files (its summary, trajectories, events and model), one
/// line of [`JOURNAL`], appended once the frame is done.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameLines {
    /// Its line of [`Summary::frames`].
    pub summary: FrameSummary,
    /// Its rows of [`TRAJECTORIES`].
    pub trajectories: Vec<TrajectoryRow>,
    /// Its events.
    pub events: Vec<FrameEvent>,
    /// Its stick model, when the run makes them.
    pub model: Option<FrameModel>,
}

/// An unfinished run's record ([`Progress`]).
pub const PROGRESS: &str = "progress.json";
/// The frames done by an unfinished run, a JSON line each ([`FrameLines`]).
pub const JOURNAL: &str = "progress-frames.jsonl";
/// The recorded input of a run on points in memory.
pub const IN_MEMORY: &str = "(points in memory)";

/// A finished run's record ([`Summary`]).
pub const SUMMARY: &str = "summary.json";
/// The contacts between parts ([`Contact`]s).
pub const CONTACTS: &str = "contacts.json";
/// The stick models ([`ModelFile`]).
pub const MODEL: &str = "model.json";
/// Each part's mean per frame ([`TrajectoryRow`]s as CSV).
pub const TRAJECTORIES: &str = "trajectories.csv";
/// The merges and splits ([`FrameEvent`]s).
pub const EVENTS: &str = "events.json";

/// A value as the run directory's JSON: pretty, with a final newline.
pub fn json_bytes<T: Serialize>(value: &T, path: &Path) -> Result<Vec<u8>, Error> {
    let mut bytes = serde_json::to_vec_pretty(value)
        .map_err(|e| protseg_voxel::Error::content(path, e.to_string()))?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Whether `name` is one of the entries a run writes in its folder (a previous run's, which
/// `protseg segment` refuses unless resumed, and [`clear`] removes).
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
    TRAJECTORIES,
    EVENTS,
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
pub fn remove_if_there(path: &Path) -> Result<(), Error> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(protseg_voxel::Error::write(path, e).into())
        }
        _ => Ok(()),
    }
}

/// Appends a frame's lines to the journal at `path`.
pub fn append_line(path: &Path, lines: &FrameLines) -> Result<(), Error> {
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
pub fn read_journal(path: &Path, done: usize) -> Result<(Vec<FrameLines>, u64), Error> {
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

/// The progress to continue from: empty for a new run on `files` (refusing a directory that
/// holds another run), or the recorded one with `resume`.
pub fn start(
    input: PathBuf,
    out: &Path,
    config: &Config,
    resume: bool,
    files: Vec<InputFile>,
) -> Result<Progress, Error> {
    let progress_path = out.join(PROGRESS);
    let fresh = Progress {
        format: FORMAT,
        config: config.clone(),
        input,
        files,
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
            return Err(finished(out, &fresh));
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
    if let Some(what) = input_difference(&saved.files, &fresh.files, saved.done) {
        return Err(Error::Usage(format!(
            "{}: the run was started on another input ({} then, {} now): {what}; resume with the same frames, or segment into a new --out",
            progress_path.display(),
            saved.input.display(),
            fresh.input.display()
        )));
    }
    remove_leftovers(out)?;
    // The same frames done, perhaps moved: `protseg render` reads them from where they are
    // now; the frames still to do are those given now (a mended frame, frames added).
    let mut saved = saved;
    saved.input = fresh.input;
    saved.files = fresh.files;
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

/// The answer to `--resume` on a finished run: [`Error::Finished`] when it was made with the
/// same options from the same frames, a usage error saying what differs otherwise.
fn finished(out: &Path, fresh: &Progress) -> Error {
    let summary = match Summary::read(out) {
        Ok(summary) => summary,
        Err(e) => return e.into(),
    };
    let path = out.join(SUMMARY);
    if summary.parameters.config != fresh.config {
        return Error::Usage(format!(
            "{}: the finished run there was made with other options ({}): segment into a new --out, or --force to replace it",
            path.display(),
            config_differences(&summary.parameters.config, &fresh.config).join(", ")
        ));
    }
    let done = summary.files.len();
    if let Some(what) = input_difference(&summary.files, &fresh.files, done).or_else(|| {
        (fresh.files.len() > done).then(|| format!("{done} frames then, {} now", fresh.files.len()))
    }) {
        return Error::Usage(format!(
            "{}: the finished run there was made from other frames ({what}): segment into a new --out, or --force to replace it",
            path.display()
        ));
    }
    Error::Finished(format!(
        "{}: the run there is finished, with the same options and frames: nothing to resume",
        out.display()
    ))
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

/// What differs between the first `done` frame files a run read (those it segmented) and
/// those it is given now, if anything.
fn input_difference(saved: &[InputFile], now: &[InputFile], done: usize) -> Option<String> {
    if now.len() < done {
        return Some(format!(
            "{done} frames were segmented, and {} are given now",
            now.len()
        ));
    }
    let (a, b) = saved.iter().zip(now).take(done).find(|(a, b)| a != b)?;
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
pub fn remove_leftovers(out: &Path) -> Result<(), Error> {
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

/// `summary.json`: a finished run's parameters, input and frames. Its keys are in alphabetical
/// order, as every version wrote them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Contacts reported ([`CONTACTS`]).
    #[serde(default)]
    pub contacts: usize,
    /// Merge and split events ([`EVENTS`]).
    pub events: usize,
    /// Frames that failed.
    pub failed_frames: usize,
    /// The frame files read (absent before format 3).
    #[serde(default)]
    pub files: Vec<InputFile>,
    /// [`FORMAT`] when written (format 1 wrote none).
    #[serde(default = "format_one")]
    pub format: u64,
    /// Per frame.
    pub frames: Vec<FrameSummary>,
    /// The input the run read (absolute when it could be made so).
    pub input: PathBuf,
    /// The options.
    pub parameters: Parameters,
    /// Seconds in all.
    pub seconds: f64,
    /// `"protseg"`.
    pub tool: String,
    /// The version of protseg that wrote it.
    pub version: String,
    /// Warnings in all.
    #[serde(default)]
    pub warnings: usize,
}

/// The options of a run, in [`Summary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    /// The configuration checked.
    pub config: Config,
    /// The eigenvectors kept.
    pub eigenvectors: Vec<usize>,
    /// The neighbourhood size chosen on the first frame (none for a run that never chose one).
    pub k: Option<usize>,
}

fn format_one() -> u64 {
    1
}

impl Summary {
    /// Reads `DIR/summary.json` of a finished run.
    pub fn read(dir: &Path) -> Result<Summary, protseg_voxel::Error> {
        use protseg_voxel::Error as E;
        let path = dir.join(SUMMARY);
        if !path.is_file() {
            return Err(E::content(
                dir,
                "not a finished `protseg segment` run (no summary.json)",
            ));
        }
        let bytes = protseg_voxel::read_file(&path)?;
        #[derive(Deserialize)]
        struct Version {
            #[serde(default = "format_one")]
            format: u64,
        }
        let version: Version =
            serde_json::from_slice(&bytes).map_err(|e| E::content(&path, e.to_string()))?;
        if version.format > FORMAT {
            return Err(E::content(
                &path,
                format!(
                    "written by a newer protseg (run directory format {}); this one reads formats 1 to {FORMAT}: update protseg",
                    version.format
                ),
            ));
        }
        serde_json::from_slice(&bytes).map_err(|e| E::content(&path, e.to_string()))
    }

    /// The frame stems, in order.
    pub fn stems(&self) -> Vec<String> {
        self.frames.iter().map(|f| f.stem.clone()).collect()
    }
}

/// `model.json`: the stick model of every frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// Per frame.
    pub frames: Vec<FrameModel>,
    /// `"protseg"`.
    pub tool: String,
    /// The version of protseg that wrote it.
    pub version: String,
}

impl ModelFile {
    /// Reads a run's `model.json` at `path`.
    pub fn read(path: &Path) -> Result<ModelFile, protseg_voxel::Error> {
        use protseg_voxel::Error as E;
        if !path.is_file() {
            return Err(E::content(
                path,
                "no stick model: segment with --model to draw one",
            ));
        }
        serde_json::from_slice(&protseg_voxel::read_file(path)?)
            .map_err(|e| E::content(path, e.to_string()))
    }
}

/// `trajectories.csv` of `rows`.
fn trajectories_csv<'a>(rows: impl Iterator<Item = &'a TrajectoryRow>) -> String {
    let mut csv = String::from("frame,cluster,x,y,z,voxels\n");
    for r in rows {
        let [x, y, z] = r.centroid;
        csv += &format!("{},{},{x},{y},{z},{}\n", r.frame, r.cluster, r.voxels);
    }
    csv
}

/// Writes the final files from the frames' `lines` and removes the progress record.
pub fn finish(out: &Path, progress: &Progress, lines: &[FrameLines]) -> Result<(), Error> {
    let frames: Vec<FrameSummary> = lines.iter().map(|l| l.summary.clone()).collect();
    let events: Vec<&FrameEvent> = lines.iter().flat_map(|l| &l.events).collect();
    let csv = trajectories_csv(lines.iter().flat_map(|l| &l.trajectories));
    write_atomic(&out.join(TRAJECTORIES), csv.as_bytes())?;
    let path = out.join(EVENTS);
    write_atomic(&path, &json_bytes(&events, &path)?)?;
    let contacts: Vec<Contact> = progress.contacts.all();
    let path = out.join(CONTACTS);
    write_atomic(&path, &json_bytes(&contacts, &path)?)?;
    if progress.config.model {
        let path = out.join(MODEL);
        let model = ModelFile {
            frames: lines.iter().filter_map(|l| l.model.clone()).collect(),
            tool: "protseg".into(),
            version: crate::VERSION.into(),
        };
        write_atomic(&path, &json_bytes(&model, &path)?)?;
    }
    let summary = Summary {
        contacts: contacts.len(),
        events: events.len(),
        failed_frames: frames.iter().filter(|f| f.error.is_some()).count(),
        files: progress.files.clone(),
        format: FORMAT,
        input: progress.input.clone(),
        parameters: Parameters {
            config: progress.config.clone(),
            eigenvectors: progress.config.lle.selection(),
            k: progress.snapshot.tracker.k,
        },
        seconds: frames
            .iter()
            .map(|f| f.seconds.read + f.seconds.segmenting() + f.seconds.write)
            .sum(),
        tool: "protseg".into(),
        warnings: frames.iter().map(|f| f.warnings.len()).sum(),
        version: crate::VERSION.into(),
        frames,
    };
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
