"""Type stubs of the curvest package (see __init__.py for the documentation)."""

from collections.abc import Mapping
from os import PathLike
from typing import Any, Iterator, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str
OPTIONS: tuple[str, ...]

ArrayLike = npt.ArrayLike
Method = Literal[
    "m-estimation",
    "one-ring",
    "rusinkiewicz",
    "meyer",
    "normal-cycle",
    "cubic-fit",
    "integral-invariant",
    "normal-sections",
]

class Curvature(Mapping[str, Any]):
    """Per-vertex results; attribute and key access."""

    k1: npt.NDArray[np.float64]
    k2: npt.NDArray[np.float64]
    mean: npt.NDArray[np.float64]
    gauss: npt.NDArray[np.float64]
    d1: npt.NDArray[np.float64]
    d2: npt.NDArray[np.float64]
    status: npt.NDArray[np.str_]
    derivatives: Optional[npt.NDArray[np.float64]]
    diagnostics: dict[str, npt.NDArray[np.float64]]
    needed_halo: Optional[float]
    def __init__(self, data: dict[str, Any]) -> None: ...
    def __getitem__(self, key: str) -> Any: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...
    @property
    def n(self) -> int: ...

class Mesh:
    """What read() gives; unpacks as (vertices, faces)."""

    vertices: npt.NDArray[np.float64]
    faces: Optional[npt.NDArray[np.int64]]
    normals: Optional[npt.NDArray[np.float64]]
    kind: Literal["mesh", "cloud"]
    format: str
    notes: str
    kept_vertices: Optional[npt.NDArray[np.int64]]
    def __getitem__(self, key: str) -> Any: ...
    def __iter__(self) -> Iterator[Any]: ...
    def __len__(self) -> int: ...
    def keys(self) -> Any: ...

def estimate(
    vertices: ArrayLike,
    faces: Optional[ArrayLike] = None,
    method: Union[Method, str] = "m-estimation",
    normals: Optional[ArrayLike] = None,
    *,
    sampler: Literal["dense", "edge"] = ...,
    loss: str = ...,
    loss_param: Optional[float] = ...,
    scale: Literal["mad", "fixed"] = ...,
    sigma: Optional[float] = ...,
    support_factor: float = ...,
    support: Literal["fixed", "adaptive"] = ...,
    fit_model: Literal["plain", "joint", "joint-refit"] = ...,
    weight: str = ...,
    thesis_normals: bool = ...,
    knn: int = ...,
    max_iter: int = ...,
    tol: float = ...,
    irls_acceleration: str = ...,
    threads: Optional[int] = ...,
    normal_weighting: Literal["area", "max", "angle", "uniform", "jet", "hybrid", "robust"] = ...,
    as_cloud: bool = ...,
    recompute_normals: bool = ...,
    viewpoint: Optional[Sequence[float]] = ...,
    normal_k: Optional[int] = ...,
    cloud_normals: Optional[Literal["jet", "pca"]] = ...,
    derivatives: bool = ...,
    keep_orientation: bool = ...,
) -> Curvature: ...
class Normals(Mapping[str, Any]):
    """Robust vertex normals; attribute and key access."""

    normals: npt.NDArray[np.float64]
    sigma: npt.NDArray[np.float64]
    inlier_share: npt.NDArray[np.float64]
    faces: npt.NDArray[np.int64]
    iterations: npt.NDArray[np.int64]
    jet_k: npt.NDArray[np.int64]
    ok: npt.NDArray[np.bool_]
    def __getitem__(self, key: str) -> Any: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...

class Smoothed(Mapping[str, Any]):
    """A smoothed mesh; attribute and key access."""

    vertices: npt.NDArray[np.float64]
    faces: npt.NDArray[np.int64]
    filtered_normals: npt.NDArray[np.float64]
    report: dict[str, Any]
    def __getitem__(self, key: str) -> Any: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...

Loss = Literal["geman-mcclure", "huber", "tukey", "cauchy", "welsch", "least-squares"]

def normals(
    vertices: ArrayLike,
    faces: ArrayLike,
    loss: Union[Loss, str] = "geman-mcclure",
    loss_param: Optional[float] = None,
    rings: Optional[int] = None,
    threads: Optional[int] = None,
) -> Normals: ...
def smooth(
    vertices: ArrayLike,
    faces: ArrayLike,
    iterations: Optional[int] = None,
    normal_iterations: Optional[int] = None,
    vertex_iterations: Optional[int] = None,
    loss: Union[Loss, str] = "geman-mcclure",
    loss_param: Optional[float] = None,
    range_factor: Optional[float] = None,
    range_scale: Optional[float] = None,
    free_boundary: bool = False,
    threads: Optional[int] = None,
) -> Smoothed: ...
def orient(vertices: ArrayLike, faces: ArrayLike) -> dict[str, Any]: ...
def read(path: Union[str, PathLike[str]], drop_non_finite: bool = False) -> Mesh: ...
def methods() -> list[tuple[str, str]]: ...
def estimate_tile(
    vertices: ArrayLike,
    core: ArrayLike,
    faces: Optional[ArrayLike] = None,
    method: Union[Method, str] = "m-estimation",
    normals: Optional[ArrayLike] = None,
    halo: Optional[float] = None,
    complete: Optional[ArrayLike] = None,
    stats: Optional[Mapping[str, Any]] = None,
    **options: Any,
) -> Curvature: ...
def surface_stats(
    vertices: ArrayLike,
    faces: Optional[ArrayLike] = None,
    normals: Optional[ArrayLike] = None,
    **options: Any,
) -> dict[str, Any]: ...
def tile_spacings(
    vertices: ArrayLike, core: ArrayLike, halo: float, **options: Any
) -> np.ndarray: ...
def stats_from_spacings(spacings: ArrayLike, mesh_noise: float = 0.0) -> dict[str, Any]: ...
def mesh_tile(vertices: ArrayLike, faces: ArrayLike, core: ArrayLike, rings: int) -> dict[str, Any]: ...
