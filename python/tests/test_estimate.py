"""curvest.estimate against the `curvest estimate` command line on generated meshes and clouds:
the same numbers, bit for bit (the CLI's CSV writes shortest round-trip floats, so parsing it
gives the computed bits back; the inputs are written the same way)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import curvest
from conftest import read_csv, run_cli, same_bits, torus, write_obj, write_xyz

CONTRACT = ("k1", "k2", "mean", "gauss")


def assert_matches_csv(r: curvest.Curvature, csv: dict) -> None:
    for name in CONTRACT:
        assert same_bits(r[name], csv[name]), name
    for name, arr in (("d1", r.d1), ("d2", r.d2)):
        for a, axis in enumerate("xyz"):
            assert same_bits(arr[:, a], csv[name + axis]), name + axis
    if r.derivatives is not None:
        for a, name in enumerate(("dk_111", "dk_112", "dk_122", "dk_222")):
            assert same_bits(r.derivatives[:, a], csv[name]), name
    assert list(r.status) == list(csv["status"])
    extra = [
        c for c in csv if c not in CONTRACT and c[:2] not in ("d1", "d2", "dk") and c != "status"
    ]
    assert sorted(extra) == sorted(r.diagnostics), (extra, list(r.diagnostics))
    for name in extra:
        assert same_bits(r.diagnostics[name], csv[name]), name


@pytest.mark.parametrize(
    "method, options, cli_args",
    [
        ("m-estimation", {}, []),
        (
            "m-estimation",
            {"loss": "huber", "support_factor": 2.5, "normal_weighting": "area", "knn": 8},
            ["--loss", "huber", "--support-factor", "2.5", "--normals", "area", "--knn", "8"],
        ),
        ("one-ring", {"derivatives": True}, ["--derivatives"]),
        ("rusinkiewicz", {}, []),
    ],
)
def test_mesh_matches_the_cli(tmp_path, cli, method, options, cli_args):
    v, f = torus()
    write_obj(tmp_path / "t.obj", v, f)
    run_cli(cli, [tmp_path / "t.obj", "-o", tmp_path / "t.csv", "--method", method, *cli_args])
    r = curvest.estimate(v, f, method=method, **options)
    assert r.n == len(v)
    assert_matches_csv(r, read_csv(tmp_path / "t.csv"))


def test_cloud_matches_the_cli_with_computed_and_given_normals(tmp_path, cli):
    v, _ = torus(noise=0.005, seed=4)
    write_xyz(tmp_path / "c.xyz", v)
    run_cli(cli, [tmp_path / "c.xyz", "-o", tmp_path / "c.csv"])
    r = curvest.estimate(v)
    assert_matches_csv(r, read_csv(tmp_path / "c.csv"))
    assert {"nx", "ny", "nz"} <= set(r.diagnostics)

    n = np.stack([r["nx"], r["ny"], r["nz"]], axis=1)
    write_xyz(tmp_path / "g.xyz", v, n)
    run_cli(cli, [tmp_path / "g.xyz", "-o", tmp_path / "g.csv", "--weight", "uniform"])
    g = curvest.estimate(v, normals=n, weight="uniform")
    assert_matches_csv(g, read_csv(tmp_path / "g.csv"))


def test_mesh_as_cloud_matches_the_cli(tmp_path, cli):
    v, f = torus(nu=24, nv=12)
    write_obj(tmp_path / "t.obj", v, f)
    run_cli(cli, [tmp_path / "t.obj", "-o", tmp_path / "t.csv", "--as-cloud", "--normal-k", "10"])
    r = curvest.estimate(v, f, as_cloud=True, normal_k=10)
    assert_matches_csv(r, read_csv(tmp_path / "t.csv"))


def test_fields_attribute_and_key_access_and_threads():
    v, f = torus(nu=24, nv=12)
    one = curvest.estimate(v, f, threads=1)
    two = curvest.estimate(v, f, threads=2)
    for name in ("k1", "k2", "mean", "gauss", "d1", "d2"):
        assert one[name] is getattr(one, name)
        assert same_bits(one[name], two[name]), name
    assert one.d1.shape == (len(v), 3) and one.k1.shape == (len(v),)
    assert set(one.status) <= {"ok", "fallback"}
    assert np.all(one.k1 >= one.k2)
    # a torus of tube radius 1: k1 is the tube's curvature, 1, up to the noise and the mesh
    assert abs(np.median(one.k1) - 1.0) < 0.1
    assert one.derivatives is None
    with pytest.raises(AttributeError, match="no field"):
        one.nope
    assert "k1" in dict(one)


def test_the_gil_is_released_while_estimating():
    """Another Python thread keeps running while an estimate runs."""
    v, f = torus(nu=90, nv=45)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    start = time.perf_counter()
    curvest.estimate(v, f, threads=1)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    # with the GIL held the other thread could not tick at all between start and end
    assert end - start > 0.02, "the estimate is too quick to tell"
    assert len(during) >= 3, (end - start, len(during))


def test_methods_and_read(tmp_path):
    names = [m for m, _ in curvest.methods()]
    assert names[0] == "m-estimation" and "one-ring" in names
    v, f = torus(nu=12, nv=6)
    write_obj(tmp_path / "t.obj", v, f)
    m = curvest.read(tmp_path / "t.obj")
    verts, faces = m
    assert same_bits(verts, v)
    assert np.array_equal(faces, f) and m.kind == "mesh" and m["format"] == "OBJ"
    write_xyz(tmp_path / "c.xyz", v, v / np.linalg.norm(v, axis=1)[:, None])
    c = curvest.read(tmp_path / "c.xyz")
    assert c.faces is None and c.normals.shape == v.shape and c.kind == "cloud"
    points, normals = c
    assert same_bits(points, v) and normals is c.normals
