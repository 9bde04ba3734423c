"""curvest: robust curvature estimation on triangle meshes and point clouds.

Principal curvatures and directions, mean curvature H and Gaussian curvature K per vertex or
point, after E. Kalogerakis' thesis ("A robust statistical approach for curvature estimation in
discretized surfaces"; robust M-estimation of the shape operator from normal variations, ch. 5),
with the baselines the thesis compares against. The numbers are those of the ``curvest``
command line (``curvest estimate``), bit for bit.

Conventions: a sphere of radius R with outward normals has k1 = k2 = +1/R; k1 >= k2;
H = (k1 + k2) / 2; K = k1 k2; d1 x d2 = n.

Functions: :func:`estimate`, :func:`normals`, :func:`smooth`, :func:`orient`, :func:`read`,
:func:`estimate_tile`, :func:`mesh_tile`, :func:`surface_stats`, :func:`tile_spacings`,
:func:`stats_from_spacings`, :func:`methods`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Iterator, Optional, Sequence

import numpy as np

from . import _curvest

__all__ = [
    "Curvature",
    "Mesh",
    "Normals",
    "Smoothed",
    "estimate",
    "normals",
    "orient",
    "smooth",
    "estimate_tile",
    "mesh_tile",
    "surface_stats",
    "stats_from_spacings",
    "tile_spacings",
    "methods",
    "read",
    "OPTIONS",
]
__version__ = _curvest.__version__

#: The keyword options of :func:`estimate`, the options of ``curvest estimate`` with Python
#: names (``--support-factor`` is ``support_factor``; ``--normals`` is ``normal_weighting``,
#: since ``normals`` is the array of given normals).
OPTIONS = (
    "sampler",
    "loss",
    "loss_param",
    "scale",
    "sigma",
    "support_factor",
    "support",
    "fit_model",
    "weight",
    "thesis_normals",
    "knn",
    "max_iter",
    "tol",
    "irls_acceleration",
    "threads",
    "normal_weighting",
    "as_cloud",
    "recompute_normals",
    "viewpoint",
    "normal_k",
    "cloud_normals",
    "derivatives",
    "keep_orientation",
)


class _Fields(Mapping):
    """Per-row numpy arrays by attribute or by key."""

    _KIND = "result"

    def __init__(self, data: dict):
        self._data = dict(data)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self[name]
        except KeyError:
            raise AttributeError(
                f"{self._KIND} has no field {name!r} (fields: {', '.join(self._data)})"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)


class Curvature(_Fields):
    """The result of :func:`estimate`: per-vertex numpy arrays, by attribute or by key.

    Fields (``n`` = number of vertices or points, in input order):

    * ``k1``, ``k2``, ``mean``, ``gauss``: float arrays of shape (n,); NaN where a vertex has no
      estimate (the CLI's empty CSV fields);
    * ``d1``, ``d2``: principal directions, (n, 3), NaN rows where there is no estimate;
    * ``status``: (n,) array of names: ``ok``, ``fallback``, ``non-orientable``,
      ``non-manifold``, ``thin`` (estimated; README's CSV section says what each means), or why there is
      no estimate (``insufficient-neighbours``, ``no-normal``, ``not-finite``, ``outlier``);
    * ``derivatives``: (n, 4) ``[C111, C112, C122, C222]`` in the principal frame when asked
      for (``derivatives=True``), else None;
    * ``diagnostics``: dict of name to (n,) float array (the CLI's extra CSV columns, such as
      the robust fit's ``iterations``; on point clouds ``nx, ny, nz``, the normals the
      curvature refers to); NaN for a missing value.

    ``result.k1`` and ``result["k1"]`` are the same array; a diagnostic is also reachable by
    its name (``result["nx"]``).
    """

    _FIELDS = ("k1", "k2", "mean", "gauss", "d1", "d2", "status", "derivatives", "diagnostics")
    _KIND = "Curvature"

    def __init__(self, data: dict):
        super().__init__(data)
        self._data["status"] = np.asarray(self._data["status"], dtype=str)

    def __getitem__(self, key: str) -> Any:
        if key in self._data:
            return self._data[key]
        if key in self._data["diagnostics"]:
            return self._data["diagnostics"][key]
        raise KeyError(key)

    @property
    def n(self) -> int:
        """Number of rows (vertices or points)."""
        return len(self._data["k1"])

    def __repr__(self) -> str:
        ok = int(np.isin(self._data["status"], ("ok", "fallback")).sum())
        return f"<curvest.Curvature: {self.n} rows, {ok} estimated; fields {list(self._data)}>"


class Mesh:
    """What :func:`read` gives: ``vertices`` (n, 3) float64, ``faces`` ((m, 3) int64 or None for
    a point cloud), ``normals`` ((n, 3) or None: a PLY's nx ny nz, an XYZ file's 6 columns),
    ``kind`` ("mesh" or "cloud"), ``format``, ``notes`` (what loading changed, as the CLI
    prints it) and ``kept_vertices`` (the file index of each kept vertex when
    ``drop_non_finite`` dropped some, else None). Attribute and key access both work;
    ``vertices, faces = curvest.read(path)`` unpacks a mesh, ``points, normals =
    curvest.read(path)`` a cloud (``normals`` None when the file has none)."""

    def __init__(self, data: dict):
        self._data = dict(data)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._data[name]
        except KeyError:
            raise AttributeError(name) from None

    def __iter__(self) -> Iterator[Any]:
        # unpacking gives the arrays: vertices, faces for a mesh; points, normals for a cloud
        second = "normals" if self._data["kind"] == "cloud" else "faces"
        return iter((self._data["vertices"], self._data[second]))

    def keys(self):
        """The field names."""
        return self._data.keys()

    def __len__(self) -> int:
        return 2

    def __repr__(self) -> str:
        f = self._data["faces"]
        return (
            f"<curvest.Mesh {self._data['kind']} ({self._data['format']}): "
            f"{len(self._data['vertices'])} vertices, {0 if f is None else len(f)} faces>"
        )


def _floats(name: str, a: Any) -> np.ndarray:
    try:
        arr = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    if arr.ndim != 2:
        raise ValueError(f"{name}: {arr.ndim}-dimensional array of shape {arr.shape}, expected (n, 3)")
    return arr


def _ints(name: str, a: Any, ndim: int) -> np.ndarray:
    arr = np.asarray(a)
    if arr.size == 0:
        arr = arr.astype(np.int64)
    if not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"{name}: dtype {arr.dtype}, expected integers (vertex indices)")
    if arr.ndim != ndim:
        shape = "(m, 3)" if ndim == 2 else "(k,)"
        raise ValueError(f"{name}: {arr.ndim}-dimensional array of shape {arr.shape}, expected {shape}")
    if arr.dtype == np.uint64 and arr.size and arr.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name}: index {arr.max()} is out of range")
    return np.ascontiguousarray(arr, dtype=np.int64)


def estimate(
    vertices: Any,
    faces: Any = None,
    method: str = "m-estimation",
    normals: Any = None,
    **options: Any,
) -> Curvature:
    """Curvature at every vertex of a triangle mesh, or every point of a point cloud.

    Parameters
    ----------
    vertices : array_like, (n, 3)
        Positions (converted to float64; every coordinate must be finite).
    faces : array_like of int, (m, 3), optional
        Triangles as vertex indices (0-based). Without faces the vertices are a point cloud.
    method : str
        One of :func:`methods` (default ``"m-estimation"``, the robust fit of the thesis,
        ch. 5). Point clouds take ``m-estimation`` only.
    normals : array_like, (n, 3), optional
        Given unit normals (normalised; a zero row means "no normal"). On a cloud they are used
        as they are unless ``recompute_normals=True``; without them a cloud's normals are
        computed (``cloud_normals``: a robust jet by default, or PCA) and oriented by
        propagation. On a mesh they replace the vertex normals.
    **options
        The options of ``curvest estimate`` with Python names (see :data:`OPTIONS` and
        ``curvest estimate --help``): ``sampler`` ("dense", "edge"), ``loss``
        ("geman-mcclure", "huber", "tukey", "cauchy", "welsch", "least-squares"),
        ``loss_param``, ``scale`` ("mad", "fixed"), ``sigma``, ``support_factor`` (3.0),
        ``support`` ("fixed", "adaptive"), ``fit_model`` ("plain", "joint", "joint-refit"),
        ``weight``, ``thesis_normals``, ``knn`` (6), ``max_iter`` (50), ``tol`` (1e-10),
        ``irls_acceleration`` ("anderson", "anderson:M", "none"), ``threads`` (worker threads
        of this call's own pool; default all cores; results do not depend on it),
        ``normal_weighting`` (meshes: "area", "max", "angle", "uniform", "jet", "hybrid",
        "robust"), ``as_cloud``, ``recompute_normals``, ``viewpoint`` ((x, y, z)),
        ``normal_k``, ``cloud_normals`` ("jet", "pca"), ``derivatives``,
        ``keep_orientation`` (meshes are oriented coherently unless True: every component's
        faces consistent, closed components outward; the CLI's ``--keep-orientation``).

    Returns
    -------
    Curvature
        See :class:`Curvature`.

    Raises
    ------
    ValueError
        Bad arrays (wrong shape, NaN or infinite coordinates, face indices out of range),
        bad option values, or a method that cannot run on the input; the message is the
        crate's.
    TypeError
        An unknown option, or an option of the wrong type.

    The GIL is released while the estimate runs.
    """
    v = _floats("vertices", vertices)
    f = None if faces is None else _ints("faces", faces, 2)
    n = None if normals is None else _floats("normals", normals)
    return Curvature(_curvest.estimate(v, f, method, n, options))


class Normals(_Fields):
    """The result of :func:`normals`, per vertex (attribute and key access):

    * ``normals``: (n, 3) unit normals, NaN rows where a vertex has no usable face;
    * ``sigma``: the robust scale of the fit's residuals (NaN where there is no normal);
    * ``inlier_share``: the share of the fitted faces' weight the loss keeps (NaN likewise);
    * ``faces``, ``iterations``: int arrays, the faces fitted and the IRLS iterations (0 where
      there is no normal);
    * ``jet_k``: int array, the neighbourhood size of the position jet where its normal was
      taken, 0 where the face fit's was kept;
    * ``ok``: bool array, the vertex has a normal.

    These are the columns of ``curvest normals -o OUT.csv``.
    """

    _KIND = "Normals"

    def __repr__(self) -> str:
        return f"<curvest.Normals: {len(self._data['ok'])} vertices, {int(self._data['ok'].sum())} with a normal>"


class Smoothed(_Fields):
    """The result of :func:`smooth`: ``vertices`` (n, 3) moved, ``faces`` (m, 3) the input's,
    ``filtered_normals`` (m, 3) the last filtered unit face normals (zero for degenerate faces)
    and ``report``, a dict: ``range_scale`` (0: the face normals show no scatter, and the mesh
    is returned unchanged), ``spatial_scale``, ``fits``, ``fits_at_cap``, ``fixed_vertices``,
    ``volume_before``, ``volume_after``."""

    _KIND = "Smoothed"

    def __repr__(self) -> str:
        return f"<curvest.Smoothed: {len(self._data['vertices'])} vertices, {len(self._data['faces'])} faces>"


def normals(
    vertices: Any,
    faces: Any,
    loss: str = "geman-mcclure",
    loss_param: Optional[float] = None,
    rings: Optional[int] = None,
    threads: Optional[int] = None,
) -> Normals:
    """Robust vertex normals of a triangle mesh: ``curvest normals`` on arrays, bit for bit.

    At each vertex a robust (IRLS) fit of the unit normals of the faces within ``rings`` rings
    (default 2: the faces of the one-ring's vertices), weighted by area, whose loss rejects the
    faces beyond a crease, so that the normal is that of the vertex's own side.

    Parameters
    ----------
    vertices : array_like, (n, 3)
        Positions (finite).
    faces : array_like of int, (m, 3)
        Triangles (0-based vertex indices).
    loss : str
        The robust loss ("geman-mcclure", "huber", "tukey", "cauchy", "welsch",
        "least-squares").
    loss_param : float, optional
        The loss's tuning constant in units of the scale (the loss's default when None).
    rings : int, optional
        1 (the incident faces) or more; default 2.
    threads : int, optional
        Worker threads of this call's pool (default all cores; results do not depend on it).

    Returns :class:`Normals`. Raises ``ValueError`` for bad arrays or parameters, with the
    crate's message. The GIL is released while it runs.
    """
    v = _floats("vertices", vertices)
    f = _ints("faces", faces, 2)
    return Normals(_curvest.normals(v, f, loss, loss_param, rings, threads))


def smooth(
    vertices: Any,
    faces: Any,
    iterations: Optional[int] = None,
    normal_iterations: Optional[int] = None,
    vertex_iterations: Optional[int] = None,
    loss: str = "geman-mcclure",
    loss_param: Optional[float] = None,
    range_factor: Optional[float] = None,
    range_scale: Optional[float] = None,
    free_boundary: bool = False,
    threads: Optional[int] = None,
) -> Smoothed:
    """Feature-preserving smoothing of a triangle mesh: ``curvest smooth`` on arrays, bit for
    bit.

    Each outer iteration filters the face normals robustly (a bilateral-style IRLS whose range
    kernel is the loss, at a scale from the MAD of neighbouring face-normal differences), then
    moves the vertices to fit the filtered normals; creases survive because the loss rejects
    the normals across them. ``None`` takes the CLI's default: ``iterations`` 3,
    ``normal_iterations`` 8, ``vertex_iterations`` 10, ``range_factor`` 1.0 (``range_scale``
    a fixed range scale instead of the estimate). Boundary vertices stay fixed unless
    ``free_boundary``.

    Returns :class:`Smoothed`. Raises ``ValueError`` for bad arrays or parameters. The GIL is
    released while it runs.
    """
    v = _floats("vertices", vertices)
    f = _ints("faces", faces, 2)
    return Smoothed(
        _curvest.smooth(
            v,
            f,
            iterations,
            normal_iterations,
            vertex_iterations,
            loss,
            loss_param,
            range_factor,
            range_scale,
            bool(free_boundary),
            threads,
        )
    )


def orient(vertices: Any, faces: Any) -> dict:
    """Coherent orientation of a triangle mesh, the first stage of :func:`estimate` (and of
    ``curvest estimate``): every connected component's faces are made consistent by a traversal
    over manifold edges, closed components are turned outward (by the sign of the enclosed
    volume) and open ones follow the majority of the input's winding.

    Returns a dict: ``faces`` ((m, 3) int64, the input's faces with some reversed,
    ``(a, b, c) -> (a, c, b)``, in the same order), the counts ``faces_flipped``,
    ``components``, ``closed_components``, ``non_orientable_components``, ``seam_edges``, and
    ``non_orientable`` ((n,) bool, vertices of a non-orientable component). Tiles
    (:func:`estimate_tile`) take their winding as given: orient the whole mesh first, and cut
    the tiles from the oriented faces, for the tile's rows to equal :func:`estimate` on the
    whole mesh.
    """
    v = _floats("vertices", vertices)
    f = _ints("faces", faces, 2)
    return dict(_curvest.orient(v, f))


def read(path: Any, drop_non_finite: bool = False) -> Mesh:
    """Reads an OBJ, PLY, OFF or XYZ file (the formats of the CLI, with its checks).

    Returns a :class:`Mesh`: ``vertices, faces = curvest.read("bunny.ply")`` for a mesh,
    ``points, normals = curvest.read("scan.xyz")`` for a point cloud (``.kind`` tells which;
    ``.normals`` also holds a mesh file's vertex normals). ``drop_non_finite``
    skips vertices with NaN or infinite coordinates (and their faces) instead of failing.

    Raises ``OSError`` when the file cannot be opened and ``ValueError`` for a malformed file;
    the message names the file, the line or element and the problem.
    """
    import os

    return Mesh(_curvest.read(os.fspath(path), bool(drop_non_finite)))


def methods() -> list:
    """The methods by name, as (name, one-line description) pairs."""
    return list(_curvest.methods())


def estimate_tile(
    vertices: Any,
    core: Any,
    faces: Any = None,
    method: str = "m-estimation",
    normals: Any = None,
    halo: Optional[float] = None,
    complete: Any = None,
    stats: Optional[Mapping[str, Any]] = None,
    **options: Any,
) -> Curvature:
    """Curvature at the core vertices of a tile: equal, bit for bit, to :func:`estimate` on the
    whole surface at those vertices (src/tile.rs in the crate).

    A tile is the core plus a halo around it, with its points in the whole surface's relative
    order (increasing global index) and, for a mesh, its faces in the whole mesh's order.

    * Point cloud (``faces`` None): ``normals`` are required (computed normals are oriented
      over the whole cloud), and ``halo`` is the promise that every point of the whole cloud
      within that distance of a core point is in the tile. The support of m-estimation at a
      point reaches ``max(support_factor x h, d_K)``; if that exceeds ``halo`` anywhere in the
      core, a ``ValueError`` gives the width needed. The result's ``needed_halo`` is the
      largest reach over the core.
    * Mesh: ``complete`` (bool per tile vertex: all its faces of the whole mesh are in the
      tile) is required; :func:`mesh_tile` cuts such a tile. A halo too narrow for the
      method's support (and the normals' rings) is a ``ValueError``.

    A mesh tile takes its winding as given, while :func:`estimate` first orients the whole mesh
    coherently: cut the tiles from the faces :func:`orient` returns (or pass
    ``keep_orientation=True`` to the whole-mesh run) for the rows to agree.

    ``core`` holds tile indices, increasing. Methods: ``m-estimation`` (the adaptive default
    needs ``stats``, the whole surface's statistics from :func:`surface_stats` or
    :func:`stats_from_spacings`, computed once and passed to every tile; ``support="fixed"``
    needs none); on meshes also ``one-ring``, ``meyer``, ``rusinkiewicz``, ``cubic-fit``.
    Options as in :func:`estimate`. Rows come back in the order of ``core``.
    """
    v = _floats("vertices", vertices)
    f = None if faces is None else _ints("faces", faces, 2)
    n = None if normals is None else _floats("normals", normals)
    c = _ints("core", core, 1)
    comp = None
    if complete is not None:
        comp = np.ascontiguousarray(complete, dtype=np.bool_)
        if comp.ndim != 1:
            raise ValueError(f"complete: shape {comp.shape}, expected (n,)")
        if len(comp) != len(v):
            raise ValueError(f"complete: {len(comp)} flags for {len(v)} vertices")
    h = None if halo is None else float(halo)
    data = _curvest.estimate_tile(v, f, c, method, n, h, comp, _stats_pair(stats), options)
    needed = data.pop("needed_halo")
    out = Curvature(data)
    out._data["needed_halo"] = needed
    return out


def _stats_pair(stats: Optional[Mapping[str, Any]]) -> Optional[tuple]:
    """``(median_spacing, mesh_noise)`` from a dict of :func:`surface_stats` (or None)."""
    if stats is None:
        return None
    try:
        m, noise = stats["median_spacing"], stats["mesh_noise"]
    except (KeyError, TypeError) as e:
        raise ValueError(
            f"stats: {stats!r} is not a dict with `median_spacing` and `mesh_noise` "
            "(as surface_stats returns)"
        ) from e
    return (None if m is None else float(m), float(noise))


def surface_stats(vertices: Any, faces: Any = None, normals: Any = None, **options: Any) -> dict:
    """The whole surface's statistics of the adaptive support, for :func:`estimate_tile`:
    ``{"median_spacing": median(h), "mesh_noise": sigma_M}``.

    ``h`` is each vertex's mean distance to its ``knn`` nearest; ``sigma_M`` the mesh's noise of
    the noise anchor (0 on clouds and where the mesh shows none). They are what
    :func:`estimate` computes on the whole surface (a mesh oriented first, as there), from a
    pass over every vertex's nearest plus at most 1,000 noise fits: much less than an estimate.
    A cloud too large for one machine takes :func:`tile_spacings` per tile and
    :func:`stats_from_spacings` instead. Options as in :func:`estimate`.
    """
    v = _floats("vertices", vertices)
    f = None if faces is None else _ints("faces", faces, 2)
    n = None if normals is None else _floats("normals", normals)
    return dict(_curvest.surface_stats(v, f, n, options))


def tile_spacings(vertices: Any, core: Any, halo: float, **options: Any) -> np.ndarray:
    """The spacing ``h`` (mean distance to the ``knn`` nearest) of a cloud tile's ``core`` points
    (tile indices, increasing), in that order: the tile's part of the whole cloud's median
    spacing. ``halo`` is the promise of :func:`estimate_tile`; a core point whose ``knn``-th
    nearest lies beyond it is a ``ValueError`` naming the width needed. Concatenate every
    tile's part (each point in one core) and pass it to :func:`stats_from_spacings`.
    """
    v = _floats("vertices", vertices)
    c = _ints("core", core, 1)
    return _curvest.tile_spacings(v, c, float(halo), options)


def stats_from_spacings(spacings: Any, mesh_noise: float = 0.0) -> dict:
    """The statistics of :func:`surface_stats` from every vertex's spacing (in any order; the
    exact median, as the whole-surface run takes it) and the mesh's noise (0 for a cloud)."""
    h = np.ascontiguousarray(spacings, dtype=np.float64)
    if h.ndim != 1:
        raise ValueError(f"spacings: shape {h.shape}, expected (n,)")
    return dict(_curvest.stats_from_spacings(h, float(mesh_noise)))


def mesh_tile(vertices: Any, faces: Any, core: Any, rings: int) -> dict:
    """Cuts the tile of ``core`` (global vertex indices, increasing) with a halo of ``rings``
    rings from a whole mesh, for :func:`estimate_tile`.

    Returns a dict: ``vertices``, ``faces`` (the tile's), ``global`` (the whole mesh's index of
    each tile vertex), ``core`` (tile indices of the core) and ``complete``.
    """
    v = _floats("vertices", vertices)
    f = _ints("faces", faces, 2)
    c = _ints("core", core, 1)
    if isinstance(rings, bool) or not isinstance(rings, (int, np.integer)) or rings < 0:
        raise ValueError(f"rings: {rings!r} is not an int >= 0")
    return dict(_curvest.mesh_tile(v, f, c, int(rings)))
