"""Shared fixtures: generated meshes and clouds, and the `curvest` command line to compare with.

The CLI is found from ``CURVEST_BIN``, else in the repository's ``target/{debug,release}``;
``.ci/run`` sets ``CURVEST_BIN``, so there the comparisons always run.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def torus(nu: int = 36, nv: int = 18, noise: float = 0.01, seed: int = 1):
    """A torus (ring radius 2, tube radius 1) over an nu x nv grid of its parameters, each cell
    split in two triangles wound around the outward normal, with Gaussian noise of standard
    deviation ``noise`` on every coordinate."""
    u = np.arange(nu) * (2 * np.pi / nu)
    v = np.arange(nv) * (2 * np.pi / nv)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    x = (2 + np.cos(vv)) * np.cos(uu)
    y = (2 + np.cos(vv)) * np.sin(uu)
    z = np.sin(vv)
    verts = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    verts = verts + np.random.default_rng(seed).normal(scale=noise, size=verts.shape)
    idx = lambda i, j: (i % nu) * nv + (j % nv)  # noqa: E731
    faces = []
    for i in range(nu):
        for j in range(nv):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            faces += [(a, b, c), (a, c, d)]
    return verts, np.array(faces, dtype=np.int64)


def write_obj(path: pathlib.Path, verts, faces=None) -> None:
    """OBJ with shortest round-trip floats (Python's repr), so the file holds the arrays' bits."""
    with open(path, "w") as f:
        for p in verts:
            f.write("v %r %r %r\n" % (float(p[0]), float(p[1]), float(p[2])))
        if faces is not None:
            for t in faces:
                f.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))


def write_xyz(path: pathlib.Path, points, normals=None) -> None:
    """XYZ (3 or 6 columns) with shortest round-trip floats."""
    with open(path, "w") as f:
        for i, p in enumerate(points):
            row = [float(x) for x in p]
            if normals is not None:
                row += [float(x) for x in normals[i]]
            f.write(" ".join(repr(x) for x in row) + "\n")


def read_csv(path: pathlib.Path) -> dict:
    """The CLI's CSV as a dict of float columns, empty fields as NaN; the `status` column as
    an array of names."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cols = {h: [] for h in header}
    for line in lines[1:]:
        for h, x in zip(header, line.split(",")):
            if h == "status":
                cols[h].append(x)
            else:
                cols[h].append(float(x) if x else np.nan)
    return {
        h: np.array(v, dtype=object if h == "status" else np.float64) for h, v in cols.items()
    }


def same_bits(a, b) -> bool:
    """Equal bit for bit, NaN where the other is NaN."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return False
    na, nb = np.isnan(a), np.isnan(b)
    if not np.array_equal(na, nb):
        return False
    return bool(np.array_equal(a[~na].view(np.uint64), b[~nb].view(np.uint64)))


@pytest.fixture(scope="module")
def cli() -> str:
    env = os.environ.get("CURVEST_BIN")
    if env:
        return env
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "curvest"
        if p.exists():
            return str(p)
    found = shutil.which("curvest")
    if found:
        return found
    pytest.skip("no curvest binary (set CURVEST_BIN)")


def run_cli(cli: str, args: list) -> None:
    r = subprocess.run([cli, "estimate", *map(str, args), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
