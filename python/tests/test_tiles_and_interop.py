"""Tiles (curvest.estimate_tile, curvest.mesh_tile) equal the whole run at their core, bit for
bit; trimesh and Open3D arrays go in as they are (where those packages import)."""

from __future__ import annotations

import numpy as np
import pytest

import curvest
from conftest import same_bits, torus

FIELDS = ("k1", "k2", "mean", "gauss", "d1", "d2")


def assert_rows(tile: curvest.Curvature, whole: curvest.Curvature, rows) -> None:
    for name in FIELDS:
        assert same_bits(tile[name], whole[name][rows]), name
    assert list(tile.status) == list(whole.status[rows])
    for name, col in tile.diagnostics.items():
        assert same_bits(col, whole.diagnostics[name][rows]), name


def test_mesh_tile_equals_the_whole_mesh():
    v, f = torus(nu=40, nv=16)
    whole = curvest.estimate(v, f, support="fixed")
    core = np.flatnonzero(v[:, 0] < -1.5)
    t = curvest.mesh_tile(v, f, core, rings=9)
    assert len(t["vertices"]) < len(v)
    got = curvest.estimate_tile(t["vertices"], t["core"], faces=t["faces"], complete=t["complete"],
                                support="fixed")
    assert np.array_equal(t["global"][t["core"]], core)
    assert_rows(got, whole, core)
    thin = curvest.mesh_tile(v, f, core, rings=1)
    with pytest.raises(ValueError, match="halo is too narrow"):
        curvest.estimate_tile(thin["vertices"], thin["core"], faces=thin["faces"],
                              complete=thin["complete"], support="fixed")


def test_tiles_of_the_oriented_faces_equal_the_whole_run_of_a_shuffled_mesh():
    v, f = torus(nu=40, nv=16)
    g = f.copy()
    flip = np.random.default_rng(11).random(len(g)) < 0.4
    g[flip] = g[flip][:, [0, 2, 1]]
    whole = curvest.estimate(v, g, support="fixed")  # oriented first, as the CLI does
    o = curvest.orient(v, g)
    assert o["faces_flipped"] > 0 and o["components"] == 1 and o["closed_components"] == 1
    assert np.array_equal(o["faces"], f)  # a closed torus wound outward: the clean faces
    core = np.flatnonzero(v[:, 0] < -1.5)
    t = curvest.mesh_tile(v, o["faces"], core, rings=9)
    got = curvest.estimate_tile(t["vertices"], t["core"], faces=t["faces"], complete=t["complete"],
                                support="fixed")
    assert_rows(got, whole, core)


def test_cloud_tile_equals_the_whole_cloud():
    v, _ = torus(nu=40, nv=16, noise=0.005)
    n = v - np.stack([2 * v[:, 0], 2 * v[:, 1], 0 * v[:, 2]], axis=1) / np.hypot(
        v[:, 0], v[:, 1]
    )[:, None]  # the torus's outward normal direction (normalised by curvest)
    whole = curvest.estimate(v, normals=n, support="fixed")
    halo = 2.0
    inside = np.flatnonzero(v[:, 0] < -1.5 + halo)  # every point within `halo` of the core
    tv, tn = v[inside], n[inside]
    core = np.flatnonzero(tv[:, 0] < -1.5)
    got = curvest.estimate_tile(tv, core, normals=tn, halo=halo, support="fixed")
    assert 0 < got.needed_halo <= halo
    assert_rows(got, _without_normals(whole), inside[core])
    with pytest.raises(ValueError, match="at least"):
        curvest.estimate_tile(tv, core, normals=tn, halo=got.needed_halo / 2, support="fixed")
    with pytest.raises(ValueError, match="needs given normals"):
        curvest.estimate_tile(tv, core, halo=halo, support="fixed")
    with pytest.raises(ValueError, match="strictly increasing"):
        curvest.estimate_tile(tv, core[::-1], normals=tn, halo=halo, support="fixed")


def warped_torus(noise: float = 0.01):
    """The 80 x 24 torus of conftest with its ring angle warped, ``u -> u + 0.5 sin(u)``: the
    spacing along the ring varies by a factor 3, and the noise is 1% of the tube radius."""
    v, f = torus(nu=80, nv=24, noise=0)
    u = np.arctan2(v[:, 1], v[:, 0])
    r = np.hypot(v[:, 0], v[:, 1])
    w = u + 0.5 * np.sin(u)
    v = np.stack([r * np.cos(w), r * np.sin(w), v[:, 2]], axis=1)
    return v + np.random.default_rng(2).normal(scale=noise, size=v.shape), f


def test_adaptive_mesh_tile_equals_the_whole_mesh_given_the_surface_stats():
    v, f = warped_torus()
    whole = curvest.estimate(v, f)  # the default, adaptive support
    stats = curvest.surface_stats(v, f)  # once, for every tile
    core = np.flatnonzero(v[:, 0] < -1.5)
    # 12 rings hold the adaptive support here (the ladder's largest ball, the pooled pass's
    # 2-ring, the normals' 3-ring; 10 are refused)
    t = curvest.mesh_tile(v, f, core, rings=12)
    assert len(t["vertices"]) < len(v)
    got = curvest.estimate_tile(t["vertices"], t["core"], faces=t["faces"],
                                complete=t["complete"], stats=stats)
    assert_rows(got, whole, core)
    thin = curvest.mesh_tile(v, f, core, rings=4)
    with pytest.raises(ValueError, match="halo is too narrow"):
        curvest.estimate_tile(thin["vertices"], thin["core"], faces=thin["faces"],
                              complete=thin["complete"], stats=stats)
    with pytest.raises(ValueError, match="statistics"):
        curvest.estimate_tile(t["vertices"], t["core"], faces=t["faces"], complete=t["complete"])


def test_adaptive_cloud_tiles_equal_the_whole_cloud_from_merged_spacings():
    v, _ = warped_torus(noise=0.005)
    n = v - np.stack([2 * v[:, 0], 2 * v[:, 1], 0 * v[:, 2]], axis=1) / np.hypot(
        v[:, 0], v[:, 1]
    )[:, None]
    whole = curvest.estimate(v, normals=n)
    left = v[:, 0] < -1.5

    def cut(in_core, halo):
        # every point within `halo` in x of the core, in global order
        x = v[:, 0]
        inside = np.flatnonzero(x < -1.5 + halo) if in_core is left else np.flatnonzero(
            x >= -1.5 - halo)
        return inside, np.flatnonzero(in_core[inside])

    # pass 1: the spacings of each tile's core, merged
    parts = []
    for in_core in (left, ~left):
        inside, core = cut(in_core, 1.0)
        parts.append(curvest.tile_spacings(v[inside], core, halo=1.0))
    stats = curvest.stats_from_spacings(np.concatenate(parts))
    assert stats == curvest.surface_stats(v, normals=n)
    # pass 2: a tile with the statistics
    inside, core = cut(left, 3.0)
    assert len(inside) < len(v)
    got = curvest.estimate_tile(v[inside], core, normals=n[inside], halo=3.0, stats=stats)
    assert 0 < got.needed_halo <= 3.0
    assert_rows(got, _without_normals(whole), inside[core])
    inside, core = cut(left, got.needed_halo / 2)
    with pytest.raises(ValueError, match="at least"):
        curvest.estimate_tile(v[inside], core, normals=n[inside], halo=got.needed_halo / 2,
                              stats=stats)
    with pytest.raises(ValueError, match="at least"):
        curvest.tile_spacings(v[inside], core, halo=1e-3)


def _without_normals(r: curvest.Curvature) -> curvest.Curvature:
    """The whole run without its nx, ny, nz columns (the tile's field has the estimator's
    columns only)."""
    d = dict(r._data)
    d["diagnostics"] = {k: c for k, c in r.diagnostics.items() if k not in ("nx", "ny", "nz")}
    return curvest.Curvature(d)


def test_trimesh_round_trip():
    trimesh = pytest.importorskip("trimesh")
    v, f = torus(nu=24, nv=12)
    m = trimesh.Trimesh(vertices=v, faces=f, process=False)
    r = curvest.estimate(m.vertices, m.faces)
    direct = curvest.estimate(v, f)
    for name in FIELDS:
        assert same_bits(r[name], direct[name]), name
    # trimesh's own vertex normals, as given normals
    g = curvest.estimate(m.vertices, m.faces, normals=m.vertex_normals)
    assert np.all(np.isfinite(g.k1))


def test_open3d_round_trip():
    o3d = pytest.importorskip("open3d")
    v, _ = torus(nu=24, nv=12)
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(v))
    r = curvest.estimate(np.asarray(pc.points))
    direct = curvest.estimate(v)
    for name in FIELDS:
        assert same_bits(r[name], direct[name]), name
