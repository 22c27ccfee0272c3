//! `protseg classify`: actions recognised from finished runs, with [`protseg_action`]'s
//! features and hidden Markov models. A run's features come from its `trajectories.csv`,
//! its frame count from `summary.json`, and its up axis from its frames (as `render` finds
//! it) unless given. The classifier reads the parts' positions ([`Kind::Positions`]); joint
//! angles, from the run's motion ([`crate::motion::Motion`]), generalised worse
//! (docs/results.md, "Action recognition") and are only measured.

use protseg_action::classify::{Classifier, Options, Prediction};
use protseg_action::features::{Angles, DIM, Kind, Observation, features_of};
use protseg_voxel::{Error, read_file, write_atomic};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file `classify train` writes and `classify predict` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// `"protseg"`.
    pub tool: String,
    /// The version that trained it.
    pub version: String,
    /// Features per frame ([`protseg_action::features::DIM`]).
    pub features: usize,
    /// The classifier.
    pub classifier: Classifier,
}

fn action_error(path: &Path, e: protseg_action::Error) -> Error {
    Error::content(path, e.to_string())
}

/// The features of `kind` of the finished run in `dir`; `up` the vertical axis, or `None` to
/// find it from the run's first frame.
pub fn run_features(dir: &Path, up: Option<usize>, kind: Kind) -> Result<Vec<Vec<f64>>, Error> {
    let run = crate::run_dir::Summary::read(dir)?;
    let up = match up {
        Some(a) => a,
        None => {
            let frames = crate::export::RunFrames::open(dir, None).map_err(|e| {
                Error::content(dir, format!("{e}; or give the vertical axis with --up"))
            })?;
            let first = frames.frame(0)?;
            crate::pictures::up_axis(&frames.input, &first.points, first.format.is_mesh())
        }
    };
    let path = dir.join(crate::run_dir::TRAJECTORIES);
    let rows: Vec<Observation> = crate::run_dir::read_trajectories(&path)?
        .into_iter()
        .map(|r| Observation {
            frame: r.frame,
            part: r.cluster,
            centroid: r.centroid,
            voxels: r.voxels,
        })
        .collect();
    let angles: Angles = if kind.needs_angles() {
        crate::motion::Motion::of(dir, None, &mut |_, _| {})?.joint_angles()
    } else {
        Angles::new()
    };
    features_of(kind, &rows, run.frames.len(), up, &angles).map_err(|e| action_error(&path, e))
}

/// Reads `labels.csv` (`run,action`, run folders relative to the file's folder).
pub fn read_labels(path: &Path) -> Result<Vec<(PathBuf, String)>, Error> {
    let text =
        String::from_utf8(read_file(path)?).map_err(|_| Error::content(path, "not UTF-8 text"))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("run,action") {
        return Err(Error::content(
            path,
            "the first line must be the header `run,action`",
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let (run, action) = line
            .rsplit_once(',')
            .ok_or_else(|| Error::content(path, format!("line {}: expected run,action", n + 2)))?;
        if action.trim().is_empty() {
            return Err(Error::content(path, format!("line {}: no action", n + 2)));
        }
        out.push((base.join(run.trim()), action.trim().to_string()));
    }
    if out.is_empty() {
        return Err(Error::content(path, "no run is labelled"));
    }
    Ok(out)
}

/// `classify train`: one model per action of the runs `labels` lists, written to `out`.
pub fn train(
    labels: &[(PathBuf, String)],
    up: Option<usize>,
    options: &Options,
    out: &Path,
    force: bool,
) -> Result<ModelFile, Error> {
    crate::target::file(out, force, "--out")?;
    if options.states == 0 {
        return Err(Error::content(
            out,
            "a model needs at least one state per action",
        ));
    }
    let mut sequences = Vec::with_capacity(labels.len());
    for (run, _) in labels {
        sequences.push(run_features(run, up, Kind::Positions)?);
    }
    let actions: Vec<String> = labels.iter().map(|(_, a)| a.clone()).collect();
    let classifier =
        Classifier::train(&sequences, &actions, options).map_err(|e| action_error(out, e))?;
    let file = ModelFile {
        tool: "protseg".into(),
        version: crate::VERSION.into(),
        features: DIM,
        classifier,
    };
    let mut bytes =
        serde_json::to_vec_pretty(&file).map_err(|e| Error::content(out, e.to_string()))?;
    bytes.push(b'\n');
    write_atomic(out, &bytes)?;
    Ok(file)
}

/// Reads a model written by [`train`].
pub fn read_model(path: &Path) -> Result<ModelFile, Error> {
    let model: ModelFile = serde_json::from_slice(&read_file(path)?)
        .map_err(|e| Error::content(path, format!("not a protseg action model: {e}")))?;
    model
        .classifier
        .validate()
        .map_err(|e| Error::content(path, format!("a damaged action model: {e}")))?;
    if model.features != DIM || model.classifier.mean.len() != DIM {
        return Err(Error::content(
            path,
            format!(
                "a model of {} features; this protseg makes {DIM}: train it again",
                model.features
            ),
        ));
    }
    Ok(model)
}

/// `classify predict`: the likeliest action of the run in `dir`.
pub fn predict(model: &ModelFile, dir: &Path, up: Option<usize>) -> Result<Prediction, Error> {
    let x = run_features(dir, up, Kind::Positions)?;
    model
        .classifier
        .predict(&x)
        .map_err(|e| action_error(dir, e))
}
