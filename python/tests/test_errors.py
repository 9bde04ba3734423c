"""Bad input raises a clear exception carrying the crate's message, never a crash or NaN."""

from __future__ import annotations

import numpy as np
import pytest

import curvest
from conftest import torus

V, F = torus(nu=12, nv=6)


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (V[:, :2], F, r"vertices: shape \(72, 2\), expected \(n, 3\)"),
        (V[0], F, r"vertices: 1-dimensional"),
        (np.zeros((0, 3)), None, r"vertices: no rows"),
        (np.where(np.arange(72)[:, None] == 5, np.nan, V), F, r"vertices\[5, 0\] is NaN"),
        (np.where(np.arange(72)[:, None] == 7, np.inf, V), F, r"vertices\[7, 0\] is inf"),
        (V, F[:, :2], r"faces: shape \(144, 2\), expected \(m, 3\)"),
        (V, np.where(F == 3, 72, F), r"faces\[\d+, \d\] is 72, outside the 72 vertices"),
        (V, np.where(F == 3, -1, F), r"faces\[\d+, \d\] is -1, outside"),
        (V, F.astype(float), r"faces: dtype float64, expected integers"),
        ([["a", "b", "c"]], None, r"vertices: not an array of numbers"),
    ],
)
def test_bad_arrays_raise_value_error(vertices, faces, message):
    with pytest.raises(ValueError, match=message):
        curvest.estimate(vertices, faces)


def test_bad_options():
    with pytest.raises(TypeError, match=r"unknown option `suport_factor` \(known: sampler"):
        curvest.estimate(V, F, suport_factor=2.0)
    with pytest.raises(TypeError, match="knn must be an int"):
        curvest.estimate(V, F, knn=2.5)
    with pytest.raises(ValueError, match=r"support_factor: -1(\.0)? must be a positive"):
        curvest.estimate(V, F, support_factor=-1.0)
    with pytest.raises(ValueError, match=r"invalid parameter `loss`: .*`hubber`"):
        curvest.estimate(V, F, loss="hubber")
    with pytest.raises(ValueError, match=r"unknown method `nope` \(known: m-estimation"):
        curvest.estimate(V, F, method="nope")
    with pytest.raises(ValueError, match="runs on meshes only"):
        curvest.estimate(V, method="meyer")
    with pytest.raises(ValueError, match="needs sigma"):
        curvest.estimate(V, F, scale="fixed")
    with pytest.raises(ValueError, match="viewpoint.*apply to point clouds|viewpoint applies"):
        curvest.estimate(V, F, viewpoint=(0, 0, 5))
    with pytest.raises(ValueError, match="normals: 3 rows for 72 vertices"):
        curvest.estimate(V, F, normals=V[:3])


def test_bad_files(tmp_path):
    with pytest.raises(OSError):
        curvest.read(tmp_path / "missing.obj")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n")
    with pytest.raises(ValueError, match=r"bad\.obj.*line 3"):
        curvest.read(bad)
