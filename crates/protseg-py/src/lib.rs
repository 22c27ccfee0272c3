//! `protseg._protseg`: the Rust side of the Python package (`python/protseg/` wraps it).
//!
//! Every function takes NumPy arrays or paths, checks them with the messages of the command
//! line, and releases the GIL while it works. Points come in as C-contiguous `float64`
//! `(N, 3)` arrays, which are read in place (the Python side makes such an array only when
//! the caller's is not one already).

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use protseg::config::{Config, Plan};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

/// The error a Python caller sees: bad input is a `ValueError`, a file that cannot be read
/// or written an `OSError`, anything else a `RuntimeError`; the message is the command's.
fn voxel_error(e: protseg::voxel::Error) -> PyErr {
    use protseg::voxel::Error as E;
    match e {
        E::Io { .. } | E::Write { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn segment_error(e: protseg::segment::Error) -> PyErr {
    use protseg::segment::Error as E;
    match e {
        E::Voxel(v) => voxel_error(v),
        E::Usage(m) => PyValueError::new_err(m),
        E::Config(m) => PyValueError::new_err(m.0),
        E::AllFailed { input: true, .. } | E::Finished(_) => PyValueError::new_err(e.to_string()),
        E::AllFailed { .. } | E::Stopped { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

/// One keyword argument as the TOML value a configuration file would hold.
fn toml_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = value.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|item| toml_value(key, item))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // NumPy scalars and other numbers.
    if let Ok(i) = value.call_method0("__index__") {
        return Ok(toml::Value::Integer(i.extract()?));
    }
    if let Ok(f) = value.call_method0("__float__") {
        return Ok(toml::Value::Float(f.extract()?));
    }
    Err(PyValueError::new_err(format!(
        "{key}={}: expected a number, a string, a bool or a list",
        value.repr()?
    )))
}

/// The plan of keyword arguments (`max_points=...` is the file's `max-points`), checked as the
/// command line checks its flags.
fn config_of(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Plan> {
    let mut table = toml::Table::new();
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            if value.is_none() {
                continue;
            }
            let key: String = key.extract()?;
            let value = toml_value(&key, &value)?;
            table.insert(key.replace('_', "-"), value);
        }
    }
    let (config, _) = Config::default()
        .overlay(&table, &[], &|_| false)
        .map_err(|e| PyValueError::new_err(e.0.replace('-', "_")))?;
    config
        .check()
        .map_err(|e| PyValueError::new_err(e.0.replace("--", "").replace('-', "_")))
}

/// The effective configuration of these keyword arguments, as the TOML `--config` reads.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn config_toml(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    config_of(kwargs)?
        .config()
        .to_toml()
        .map_err(|e| PyRuntimeError::new_err(e.0))
}

/// Runs `work` without the GIL on `threads` workers (all cores when `None`).
fn without_gil<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    // 0 asks rayon for one thread per core.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the threads: {e}")))?;
    Ok(py.detach(|| pool.install(work)))
}

/// Points as `(N, 3)` rows, read in place.
fn rows<'a>(array: &'a PyReadonlyArray2<'_, f64>) -> PyResult<&'a [[f64; 3]]> {
    let shape = array.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "points must be an (N, 3) array; this one is ({}, {})",
            shape[0], shape[1]
        )));
    }
    let flat = array
        .as_slice()
        .map_err(|_| PyValueError::new_err("points must be a C-contiguous array"))?;
    let (rows, rest) = flat.as_chunks::<3>();
    debug_assert!(rest.is_empty());
    Ok(rows)
}

/// Segments `frames` (a path, or a list of (N, 3) float64 arrays) into the run folder `out`;
/// returns the frames' summaries as JSON. `progress(done, total)` is called after each frame.
#[pyfunction]
#[pyo3(signature = (frames, out, force=false, progress=None, threads=None, **kwargs))]
fn segment(
    py: Python<'_>,
    frames: &Bound<'_, PyAny>,
    out: PathBuf,
    force: bool,
    progress: Option<Py<PyAny>>,
    threads: Option<usize>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<usize> {
    let plan = config_of(kwargs)?;
    protseg::target::folder(&out, force, "out")
        .map_err(|e| PyValueError::new_err(e.to_string().replace("--force", "force=True")))?;
    if force {
        protseg::run_dir::clear(&out).map_err(segment_error)?;
    }
    let mut failure: Option<PyErr> = None;
    let mut on_frame = |done: usize, total: usize, _: &protseg::run_dir::FrameSummary| {
        if let (Some(callback), None) = (&progress, &failure) {
            Python::attach(|py| {
                if let Err(e) = callback.call1(py, (done, total)) {
                    failure = Some(e);
                }
            });
        }
    };
    let outcome = if let Ok(path) = frames.extract::<PathBuf>() {
        without_gil(py, threads, || {
            protseg::segment::segment(&path, &out, &plan, false, &mut on_frame)
        })?
    } else {
        let arrays: Vec<PyReadonlyArray2<'_, f64>> = frames
            .try_iter()?
            .map(|a| a.and_then(|a| a.extract::<PyReadonlyArray2<'_, f64>>()))
            .collect::<PyResult<_>>()?;
        let points: Vec<&[[f64; 3]]> = arrays.iter().map(rows).collect::<PyResult<_>>()?;
        without_gil(py, threads, || {
            protseg::segment::segment_points(&points, &out, &plan, &mut on_frame)
        })?
    };
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(outcome.map_err(segment_error)?.frames.len())
}

/// The LLE embedding of `points`: `(embedding (N, D) with NaN rows for points outside the
/// largest connected component, unit covariance; the D eigenvalues; the components)`.
#[pyfunction]
#[pyo3(signature = (points, n_neighbors, eigenvectors, reg, threads=None))]
fn embed<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    n_neighbors: usize,
    eigenvectors: Vec<usize>,
    reg: f64,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyArray1<f64>>, usize)> {
    let rows = rows(&points)?;
    let params = protseg::lle::Params {
        k: n_neighbors,
        eigenvectors,
        reg,
        ..protseg::lle::Params::default()
    };
    let e = without_gil(py, threads, || protseg::lle::embed(rows, &params))?
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = e.dims;
    let mut full = vec![f64::NAN; rows.len() * d];
    for (i, row) in e.rows() {
        full[i * d..(i + 1) * d].copy_from_slice(e.row(row));
    }
    let embedding = PyArray1::from_vec(py, full).reshape([rows.len(), d])?;
    Ok((
        embedding.into_any(),
        PyArray1::from_vec(py, e.eigenvalues.clone()),
        e.components,
    ))
}

/// Reads a frame file as the command does: `(N, 3)` float64 points (a mesh's voxel centres
/// with `voxel_size`, its vertices without).
#[pyfunction]
#[pyo3(signature = (path, voxel_size=None, surface=false))]
fn read<'py>(
    py: Python<'py>,
    path: PathBuf,
    voxel_size: Option<f64>,
    surface: bool,
) -> PyResult<(Bound<'py, PyAny>, String)> {
    use protseg::voxel::frame::{Contents, ReadOptions, read_contents};
    use protseg::voxel::mesh::Fill;
    if let Some(v) = voxel_size.filter(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(PyValueError::new_err(format!(
            "voxel_size {v} must be positive"
        )));
    }
    let options = ReadOptions {
        voxel_size,
        fill: if surface { Fill::Surface } else { Fill::Solid },
    };
    let contents = py
        .detach(|| read_contents(&path, &options))
        .map_err(voxel_error)?;
    let (points, format) = match contents {
        Contents::Mesh(mesh, format) => (mesh.vertices, format),
        Contents::Frame(frame) => (frame.points, frame.format),
    };
    let n = points.len();
    let array = PyArray1::from_vec(py, points.into_flattened()).reshape([n, 3])?;
    Ok((array.into_any(), format.name().to_string()))
}

/// The scores of predicted labels against true ones, frame by frame, as JSON
/// (`{"frames": [...], "mean": {...}}`); `pred` and `truth` are lists of int32 arrays, or a
/// run folder and a fixture folder.
#[pyfunction]
fn scores(pred: &Bound<'_, PyAny>, truth: &Bound<'_, PyAny>) -> PyResult<String> {
    let py = pred.py();
    let json = if let (Ok(p), Ok(t)) = (pred.extract::<PathBuf>(), truth.extract::<PathBuf>()) {
        let (frames, mean) = py
            .detach(|| protseg::report::score(&p, &t))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        serde_json::json!({ "frames": frames, "mean": mean })
    } else {
        let (p, t) = (label_arrays(pred)?, label_arrays(truth)?);
        if p.len() != t.len() {
            return Err(PyValueError::new_err(format!(
                "{} predicted frames for {} true ones",
                p.len(),
                t.len()
            )));
        }
        let mut evaluator = protseg::eval::Evaluator::new(Vec::new());
        for (i, (p, t)) in p.iter().zip(&t).enumerate() {
            let (p, t) = (p.as_slice()?, t.as_slice()?);
            evaluator
                .frame(&format!("{i:04}"), p, t, None)
                .map_err(|e| PyValueError::new_err(format!("frame {i}: {e}")))?;
        }
        serde_json::json!({ "frames": evaluator.frames(), "mean": evaluator.mean() })
    };
    Ok(json.to_string())
}

/// `up` as an axis: "x", "y", "z", or `None` to find it from each run's frames.
fn up_of(up: Option<&str>) -> PyResult<Option<usize>> {
    protseg::cli::up_axis(up.unwrap_or("auto"))
        .map_err(|m| PyValueError::new_err(m.replace("--", "")))
}

/// `protseg classify train`: trains one model per action of the runs `labels` (a CSV file,
/// `run,action`) lists, writes it to `out`, and returns the actions.
#[pyfunction]
#[pyo3(signature = (labels, out, states=None, up=None, force=false))]
fn classify_train(
    py: Python<'_>,
    labels: PathBuf,
    out: PathBuf,
    states: Option<usize>,
    up: Option<&str>,
    force: bool,
) -> PyResult<Vec<String>> {
    let up = up_of(up)?;
    let defaults = protseg::action::classify::Options::default();
    let options = protseg::action::classify::Options {
        states: states.unwrap_or(defaults.states),
        ..defaults
    };
    let model = py
        .detach(|| {
            let labels = protseg::actions::read_labels(&labels)?;
            protseg::actions::train(&labels, up, &options, &out, force)
        })
        .map_err(voxel_error)?;
    Ok(model
        .classifier
        .actions
        .into_iter()
        .map(|(name, _)| name)
        .collect())
}

/// `protseg classify predict`: `(run, action, score)` for each run folder.
#[pyfunction]
#[pyo3(signature = (runs, model, up=None))]
fn classify_predict(
    py: Python<'_>,
    runs: Vec<PathBuf>,
    model: PathBuf,
    up: Option<&str>,
) -> PyResult<Vec<(String, String, f64)>> {
    let up = up_of(up)?;
    py.detach(|| {
        let model = protseg::actions::read_model(&model)?;
        runs.iter()
            .map(|run| {
                let p = protseg::actions::predict(&model, run, up)?;
                Ok((run.display().to_string(), p.action, p.score))
            })
            .collect::<Result<Vec<_>, protseg::voxel::Error>>()
    })
    .map_err(voxel_error)
}

/// A list of int32 label arrays, read in place.
fn label_arrays<'py>(list: &Bound<'py, PyAny>) -> PyResult<Vec<PyReadonlyArray1<'py, i32>>> {
    list.try_iter()?
        .map(|a| a.and_then(|a| a.extract::<PyReadonlyArray1<'py, i32>>()))
        .collect()
}

/// Each part's pose per frame as `export --poses` writes it (CSV): of the run folder `run`
/// (its frames read from where it read them), or of `frames` (a list of (N, 3) float64
/// arrays) labelled `labels` (a list of int32 arrays).
#[pyfunction]
#[pyo3(signature = (run=None, frames=None, labels=None))]
fn poses(
    py: Python<'_>,
    run: Option<PathBuf>,
    frames: Option<&Bound<'_, PyAny>>,
    labels: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    use protseg::motion::Motion;
    let motion = match (run, frames, labels) {
        (Some(run), None, None) => py
            .detach(|| Motion::of(&run, None, &mut |_, _| {}))
            .map_err(voxel_error)?,
        (None, Some(frames), Some(labels)) => {
            let arrays: Vec<PyReadonlyArray2<'_, f64>> = frames
                .try_iter()?
                .map(|a| a.and_then(|a| a.extract::<PyReadonlyArray2<'_, f64>>()))
                .collect::<PyResult<_>>()?;
            let labels = label_arrays(labels)?;
            if arrays.len() != labels.len() {
                return Err(PyValueError::new_err(format!(
                    "{} frames and {} label arrays",
                    arrays.len(),
                    labels.len()
                )));
            }
            let mut given = Vec::with_capacity(arrays.len());
            for (t, (a, l)) in arrays.iter().zip(&labels).enumerate() {
                let l = l
                    .as_slice()
                    .map_err(|_| PyValueError::new_err("labels must be C-contiguous"))?;
                given.push((
                    format!("{t}"),
                    PathBuf::from(format!("frame {t}")),
                    rows(a)?.to_vec(),
                    l.to_vec(),
                ));
            }
            py.detach(|| Motion::from_frames(given.into_iter().map(Ok), Path::new("the frames")))
                .map_err(voxel_error)?
        }
        _ => {
            return Err(PyValueError::new_err(
                "give a run folder, or frames and their labels",
            ));
        }
    };
    Ok(motion.poses_csv())
}

/// The module.
#[pymodule]
fn _protseg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", protseg::VERSION)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(embed, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(scores, m)?)?;
    m.add_function(wrap_pyfunction!(config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(classify_train, m)?)?;
    m.add_function(wrap_pyfunction!(classify_predict, m)?)?;
    m.add_function(wrap_pyfunction!(poses, m)?)?;
    Ok(())
}
