"""Type stubs of protseg's compiled module (the functions that protseg/__init__.py wraps)."""

import os
from typing import Any, Callable, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

def segment(
    frames: Union[str, "os.PathLike[str]", Sequence[npt.NDArray[np.float64]]],
    out: Union[str, "os.PathLike[str]"],
    force: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
    threads: Optional[int] = None,
    **kwargs: Any,
) -> int:
    """Segments the frames into the run folder `out`; returns the number of frames."""

def embed(
    points: npt.NDArray[np.float64],
    n_neighbors: int,
    eigenvectors: Sequence[int],
    reg: float,
    threads: Optional[int] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], int]:
    """(embedding with unit covariance and NaN rows outside the largest component,
    eigenvalues, number of connected components)."""

def read(
    path: Union[str, "os.PathLike[str]"], voxel_size: Optional[float] = None, surface: bool = False
) -> Tuple[npt.NDArray[np.float64], str]:
    """(points (N, 3) float64, format name)."""

def scores(pred: Any, truth: Any) -> str:
    """The scores as JSON: {"frames": [...], "mean": {...}}."""

def config_toml(**kwargs: Any) -> str:
    """The effective configuration as TOML."""

def classify_train(
    labels: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    states: Optional[int] = None,
    up: Optional[str] = None,
    force: bool = False,
) -> list[str]:
    """Trains one HMM per action of the labelled runs; writes the model; returns the actions."""

def classify_predict(
    runs: Sequence[Union[str, "os.PathLike[str]"]],
    model: Union[str, "os.PathLike[str]"],
    up: Optional[str] = None,
) -> list[Tuple[str, str, float]]:
    """(run, action, score per frame) for each run."""

def poses(
    run: Optional[Union[str, "os.PathLike[str]"]] = None,
    frames: Optional[Sequence[npt.NDArray[np.float64]]] = None,
    labels: Optional[Sequence[npt.NDArray[np.int32]]] = None,
) -> str:
    """Each part's pose per frame as CSV (`protseg export --poses`), of a run or of frames."""
