"""protseg: model-free, temporally coherent segmentation of moving 3-D articulated bodies.

After Cuzzolin, Mateus and Horaud, *Robust Temporally Coherent Laplacian Protrusion
Segmentation of 3D Articulated Bodies*. The work is done by the same Rust code as the
``protseg`` command, with the GIL released; arrays go in and come out as NumPy arrays.

>>> import protseg
>>> frames = [protseg.read(p) for p in sorted(paths)]            # (N_i, 3) float64 each
>>> result = protseg.segment(frames, neighbors=14, max_points=20000)
>>> result.labels[0]                                              # int32, one per point
>>> protseg.LocallyLinearEmbedding(n_neighbors=12, n_components=3).fit_transform(frames[0])
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
import tempfile
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np

from . import _protseg

__all__ = [
    "LocallyLinearEmbedding",
    "Segmentation",
    "config",
    "predict_actions",
    "read",
    "scores",
    "segment",
    "train_actions",
    "__version__",
]

__version__: str = _protseg.__version__

PathLike = Union[str, "os.PathLike[str]"]

#: The dtype of :attr:`Segmentation.trajectories`: one row per cluster and frame.
TRAJECTORY_DTYPE = np.dtype(
    [("frame", "i8"), ("cluster", "i8"), ("x", "f8"), ("y", "f8"), ("z", "f8"), ("voxels", "i8")]
)

#: The dtype of :attr:`Segmentation.poses`: one row per part and frame it is in; the rigid
#: motion ``x -> R x + t`` (``R`` the unit quaternion ``qw, qx, qy, qz``) mapping the part's
#: voxels in the frame where it was first seen onto its voxels in this one, and the fit's
#: root mean square residual in voxels.
POSE_DTYPE = np.dtype(
    [("frame", "i8"), ("id", "i8"), ("qw", "f8"), ("qx", "f8"), ("qy", "f8"), ("qz", "f8"),
     ("tx", "f8"), ("ty", "f8"), ("tz", "f8"), ("residual", "f8")]
)

#: The dtype of :attr:`Segmentation.events`: one row per merge or split.
EVENT_DTYPE = np.dtype([("frame", "i8"), ("kind", "U5"), ("into", "i8"), ("clusters", "O")])


def _points(array: Any, where: str) -> np.ndarray:
    """An (N, 3) C-contiguous float64 array: the caller's own when it is one already."""
    a = np.asarray(array)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{where}: points must be an (N, 3) array; got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.number):
        raise ValueError(f"{where}: points must be numbers; got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass
class Segmentation:
    """The result of :func:`segment`.

    Attributes:
        labels: per frame, an int32 array with one label per input point, in the input's
            order (-1: unassigned); the same label is the same body part in every frame.
        trajectories: the centroid of every cluster at every frame (``TRAJECTORY_DTYPE``).
        events: the merges and splits (``EVENT_DTYPE``; ``clusters`` holds the ids involved).
        summary: the run's ``summary.json`` (configuration, per-frame figures, timings).
        stems: the frames' names.
        out: the run folder, when one was asked for (``out=``); otherwise ``None``.
        poses: each part's rigid pose per frame (``POSE_DTYPE``), as ``protseg export
            --poses`` writes them; fitted on first use, from the frames and labels.
    """

    labels: list
    trajectories: np.ndarray
    events: np.ndarray
    summary: dict
    stems: list = field(default_factory=list)
    out: Optional[pathlib.Path] = None
    # What fits the poses (export --poses's CSV), and what holds the run it reads until then.
    _poses_of: Optional[Callable[[], str]] = field(default=None, repr=False, compare=False)
    _keep: Any = field(default=None, repr=False, compare=False)
    _poses: Optional[np.ndarray] = field(default=None, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.labels)

    @property
    def poses(self) -> np.ndarray:
        if self._poses is None:
            text = self._poses_of() if self._poses_of is not None else ""
            self._poses = _poses(text) if text else np.empty(0, dtype=POSE_DTYPE)
            self._poses_of = None
            if self._keep is not None:
                self._keep.cleanup()
                self._keep = None
        return self._poses


def _load_run(out: pathlib.Path) -> Segmentation:
    """A finished run folder as a :class:`Segmentation`."""
    summary = json.loads((out / "summary.json").read_text())
    stems = [f["frame"] for f in summary["frames"]]
    labels = [np.load(out / "labels" / f"{stem}.npy") for stem in stems]
    with open(out / "trajectories.csv", newline="") as f:
        rows = [
            (int(r["frame"]), int(r["cluster"]), float(r["x"]), float(r["y"]), float(r["z"]),
             int(r["voxels"]))
            for r in csv.DictReader(f)
        ]
    trajectories = np.array(rows, dtype=TRAJECTORY_DTYPE)
    events_json = json.loads((out / "events.json").read_text())
    events = np.empty(len(events_json), dtype=EVENT_DTYPE)
    for i, e in enumerate(events_json):
        events[i] = (e["frame"], e["kind"], e["into"], list(e["clusters"]))
    return Segmentation(labels, trajectories, events, summary, stems)


def _poses(text: str) -> np.ndarray:
    """``export --poses``'s CSV as a ``POSE_DTYPE`` array."""
    rows = [
        (int(r["frame"]), int(r["id"]), *(float(r[k]) for k in POSE_DTYPE.names[2:]))
        for r in csv.DictReader(text.splitlines())
    ]
    return np.array(rows, dtype=POSE_DTYPE)


def segment(
    frames: Union[PathLike, Sequence[Any]],
    *,
    out: Optional[PathLike] = None,
    force: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
    threads: Optional[int] = None,
    **config: Any,
) -> Segmentation:
    """Segments a sequence into body parts with stable identities.

    Args:
        frames: a folder of frame files, a glob or a ``manifest.json`` (as the command reads),
            or a list of (N_i, 3) arrays, one per frame. Arrays that are C-contiguous float64
            are read in place; others are converted once.
        out: a folder to keep the run in (the command's files: labels, trajectories.csv,
            events.json, summary.json); by default a temporary one, removed afterwards (for
            frame files, once the result's ``poses`` are fitted or the result is gone; with
            ``out=``, the poses are fitted from that folder, which must still be there). A run
            of arrays records no frame files: ``protseg view`` and ``protseg export`` of it
            need the frames as files (``--input``).
        force: write into a non-empty ``out`` (a previous run there is replaced).
        progress: called as ``progress(done, total)`` after each frame.
        threads: worker threads (default: all cores).
        **config: the options of ``protseg segment``, with underscores: ``method``,
            ``neighbors`` (a number or ``"auto"``), ``dims``, ``eigenvectors``, ``reg``,
            ``voxel_size`` (meshes only), ``seed``, ``propagation``, ``persistence``,
            ``max_points`` (a number or ``"all"``), ``extremity_reach``, ``model``.
            Checked as the command checks its flags: a ``ValueError`` names what to change.

    Returns:
        A :class:`Segmentation`; its labels are exactly the command's for the same frames
        and options.
    """
    if isinstance(frames, (str, os.PathLike)):
        source: Any = os.fspath(frames)
    else:
        source = [_points(f, f"frame {i}") for i, f in enumerate(frames)]
        if not source:
            raise ValueError("no frames given")
    def finished(run: pathlib.Path, keep: Any = None) -> Segmentation:
        result = _load_run(run)
        if isinstance(source, str):
            result._poses_of = lambda: _protseg.poses(run=os.fspath(run))
        else:
            labels = result.labels
            result._poses_of = lambda: _protseg.poses(frames=source, labels=labels)
        result._keep = keep
        return result

    if out is None:
        # A run of arrays is read back and removed; a run of files is kept (in a temporary
        # folder, removed with the result or once its poses are fitted) for the poses.
        tmp = tempfile.TemporaryDirectory(prefix="protseg-")
        try:
            run = pathlib.Path(tmp.name) / "run"
            _protseg.segment(source, os.fspath(run), False, progress, threads, **config)
            result = finished(run, keep=tmp if isinstance(source, str) else None)
        except BaseException:
            tmp.cleanup()
            raise
        if result._keep is None:
            tmp.cleanup()
        return result
    run = pathlib.Path(out)
    _protseg.segment(source, os.fspath(run), force, progress, threads, **config)
    result = finished(run)
    result.out = run
    return result


def config(**config: Any) -> str:
    """The effective configuration of these options as TOML (``protseg segment --config``
    reads it back); a ``ValueError`` for an option the command would refuse."""
    return _protseg.config_toml(**config)


def read(path: PathLike, *, voxel_size: Optional[float] = None, surface: bool = False) -> np.ndarray:
    """Reads a frame file (.npy, .xyz, .txt, .csv, .ply, .binvox, .obj, .off) as the command
    does: an (N, 3) float64 array of points; a mesh gives its vertices, or with
    ``voxel_size`` its voxel centres (the solid, or its shell with ``surface=True``)."""
    points, _format = _protseg.read(os.fspath(path), voxel_size, surface)
    return points


def scores(pred: Union[PathLike, Sequence[Any]], truth: Union[PathLike, Sequence[Any]]) -> dict:
    """The paper's scores of a segmentation against ground truth, frame by frame.

    ``pred`` and ``truth`` are lists of per-frame label arrays (one int per point, in the same
    order; -1 for none), or a run folder and a fixture folder (then the a-priori segmentations
    of the fixture are scored too, as ``protseg eval`` does). Returns
    ``{"frames": [...], "mean": {...}}`` with consistency, coarsening, clusters, purity and
    the clustering indices.
    """
    if isinstance(pred, (str, os.PathLike)) and isinstance(truth, (str, os.PathLike)):
        return json.loads(_protseg.scores(os.fspath(pred), os.fspath(truth)))
    p = [np.ascontiguousarray(a, dtype=np.int32) for a in pred]
    t = [np.ascontiguousarray(a, dtype=np.int32) for a in truth]
    return json.loads(_protseg.scores(p, t))


def train_actions(
    labels: PathLike, out: PathLike, *, states: Optional[int] = None, up: Optional[str] = None,
    force: bool = False,
) -> list:
    """``protseg classify train``: one hidden Markov model per action of the runs that
    ``labels`` (a CSV file with the header ``run,action``) lists, written to ``out``.

    ``states``: hidden states per action (the command's default when ``None``); ``up``: the
    vertical axis ("x", "y", "z"), found from each run's frames when ``None``.
    Returns the actions, in the model's order."""
    return _protseg.classify_train(os.fspath(labels), os.fspath(out), states, up, force)


def predict_actions(runs: Sequence[PathLike], model: PathLike, *, up: Optional[str] = None) -> list:
    """``protseg classify predict``: ``(run, action, score)`` for each run folder, the score
    being the model's log-likelihood of the run per frame."""
    return _protseg.classify_predict([os.fspath(r) for r in runs], os.fspath(model), up)


class LocallyLinearEmbedding:
    """Locally linear embedding of 3-D points, with scikit-learn's conventions.

    The same estimator as ``sklearn.manifold.LocallyLinearEmbedding(method="standard")``:
    ``fit(X)`` sets ``embedding_`` (the ``n_components`` eigenvectors of M after the
    constant one, each of unit norm) and ``reconstruction_error_`` (the sum of their
    eigenvalues); ``fit_transform(X)`` returns ``embedding_``. It matches scikit-learn's
    output up to each column's sign (which ARPACK leaves arbitrary), on sparse matrices and
    with the GIL released, far faster at tens of thousands of points.

    Differences: X must be (N, 3) (points in space, what protseg segments); points outside
    the largest connected component of the neighbourhood graph get NaN rows (scikit-learn
    would embed a disconnected graph meaninglessly); ``transform`` of new points is not
    offered.
    """

    def __init__(
        self,
        n_neighbors: int = 5,
        n_components: int = 2,
        *,
        reg: float = 1e-3,
        eigen_solver: str = "auto",
        method: str = "standard",
        n_jobs: Optional[int] = None,
        random_state: Any = None,
    ) -> None:
        self.n_neighbors = n_neighbors
        self.n_components = n_components
        self.reg = reg
        self.eigen_solver = eigen_solver
        self.method = method
        self.n_jobs = n_jobs
        self.random_state = random_state

    def get_params(self, deep: bool = True) -> dict:
        """The constructor's arguments, as scikit-learn's estimators give them."""
        return {
            "n_neighbors": self.n_neighbors,
            "n_components": self.n_components,
            "reg": self.reg,
            "eigen_solver": self.eigen_solver,
            "method": self.method,
            "n_jobs": self.n_jobs,
            "random_state": self.random_state,
        }

    def set_params(self, **params: Any) -> "LocallyLinearEmbedding":
        """Sets constructor arguments by name."""
        for key, value in params.items():
            if key not in self.get_params():
                raise ValueError(f"unknown parameter {key!r}; the parameters are {sorted(self.get_params())}")
            setattr(self, key, value)
        return self

    def fit(self, X: Any, y: Any = None) -> "LocallyLinearEmbedding":
        """Computes the embedding of X, an (N, 3) array of points."""
        if self.method != "standard":
            raise ValueError(f"method={self.method!r}: only 'standard' LLE is implemented")
        if self.eigen_solver not in ("auto", "arpack"):
            raise ValueError(
                f"eigen_solver={self.eigen_solver!r}: expected 'auto' or 'arpack' (both use "
                "protseg's shift-invert Lanczos solver)"
            )
        if int(self.n_neighbors) < 1 or int(self.n_components) < 1:
            raise ValueError("n_neighbors and n_components must be at least 1")
        points = _points(X, "X")
        embedding, eigenvalues, components = _protseg.embed(
            points,
            int(self.n_neighbors),
            list(range(1, int(self.n_components) + 1)),
            float(self.reg),
            self.n_jobs if self.n_jobs is None or self.n_jobs > 0 else None,
        )
        kept = int(np.count_nonzero(~np.isnan(embedding[:, 0])))
        # protseg's embedding has unit covariance; scikit-learn's columns have unit norm.
        self.embedding_ = embedding / np.sqrt(kept)
        self.eigenvalues_ = np.sort(eigenvalues)
        self.reconstruction_error_ = float(np.sum(eigenvalues))
        self.n_features_in_ = 3
        self.n_connected_components_ = components
        return self

    def fit_transform(self, X: Any, y: Any = None) -> np.ndarray:
        """Computes the embedding of X and returns it, (N, n_components)."""
        return self.fit(X).embedding_
