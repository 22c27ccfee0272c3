"""Type stubs of the protseg package."""

import os
import pathlib
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str
PathLike = Union[str, "os.PathLike[str]"]
TRAJECTORY_DTYPE: np.dtype
EVENT_DTYPE: np.dtype

class Segmentation:
    labels: list[npt.NDArray[np.int32]]
    trajectories: np.ndarray
    events: np.ndarray
    summary: dict[str, Any]
    stems: list[str]
    out: Optional[pathlib.Path]
    def __len__(self) -> int: ...

def segment(
    frames: Union[PathLike, Sequence[npt.ArrayLike]],
    *,
    out: Optional[PathLike] = None,
    force: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
    threads: Optional[int] = None,
    method: str = ...,
    neighbors: Union[int, str] = ...,
    dims: int = ...,
    eigenvectors: Optional[Sequence[int]] = ...,
    reg: float = ...,
    voxel_size: Optional[float] = ...,
    seed: int = ...,
    propagation: str = ...,
    persistence: int = ...,
    max_points: Union[int, str] = ...,
    extremity_reach: float = ...,
    model: bool = ...,
) -> Segmentation: ...
def config(**config: Any) -> str: ...
def read(path: PathLike, *, voxel_size: Optional[float] = None, surface: bool = False) -> npt.NDArray[np.float64]: ...
def scores(pred: Union[PathLike, Sequence[npt.ArrayLike]], truth: Union[PathLike, Sequence[npt.ArrayLike]]) -> dict[str, Any]: ...

class LocallyLinearEmbedding:
    n_neighbors: int
    n_components: int
    reg: float
    eigen_solver: str
    method: str
    n_jobs: Optional[int]
    random_state: Any
    embedding_: npt.NDArray[np.float64]
    eigenvalues_: npt.NDArray[np.float64]
    reconstruction_error_: float
    n_features_in_: int
    n_connected_components_: int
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
    ) -> None: ...
    def get_params(self, deep: bool = True) -> dict[str, Any]: ...
    def set_params(self, **params: Any) -> "LocallyLinearEmbedding": ...
    def fit(self, X: npt.ArrayLike, y: Any = None) -> "LocallyLinearEmbedding": ...
    def fit_transform(self, X: npt.ArrayLike, y: Any = None) -> npt.NDArray[np.float64]: ...
