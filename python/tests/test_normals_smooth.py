"""curvest.normals and curvest.smooth against `curvest normals` and `curvest smooth`, and the
estimate pipeline's orientation, cloud-normal and outlier stages against `curvest estimate`: the
same numbers, bit for bit."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import curvest
from conftest import read_csv, run_cli, same_bits, torus, write_obj, write_xyz
from test_estimate import assert_matches_csv


def run(cli: str, command: str, args: list) -> None:
    r = subprocess.run([cli, command, *map(str, args), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def shuffled(faces: np.ndarray, share: float, seed: int) -> np.ndarray:
    """The faces with a random `share` of them reversed ((a, b, c) -> (a, c, b))."""
    f = faces.copy()
    flip = np.random.default_rng(seed).random(len(f)) < share
    f[flip] = f[flip][:, [0, 2, 1]]
    return f


@pytest.mark.parametrize(
    "options, cli_args",
    [({}, []), ({"loss": "huber", "rings": 1}, ["--loss", "huber", "--rings", "1"])],
)
def test_normals_match_the_cli(tmp_path, cli, options, cli_args):
    v, f = torus(noise=0.02, seed=3)
    write_obj(tmp_path / "t.obj", v, f)
    run(cli, "normals", [tmp_path / "t.obj", "-o", tmp_path / "n.csv", *cli_args])
    csv = read_csv(tmp_path / "n.csv")
    r = curvest.normals(v, f, **options)
    for a, name in enumerate(("nx", "ny", "nz")):
        assert same_bits(r.normals[:, a], csv[name]), name
    for name in ("sigma", "inlier_share"):
        assert same_bits(r[name], csv[name]), name
    assert np.array_equal(r.faces, csv["faces"].astype(np.int64))
    assert np.array_equal(r.iterations, csv["iterations"].astype(np.int64))
    assert np.array_equal(r.jet_k, csv["jet_k"].astype(np.int64))
    assert r.ok.all()
    # unit normals, on the torus's outward side (noise 0.02 against a tube radius of 1)
    assert np.allclose(np.linalg.norm(r.normals, axis=1), 1.0, atol=1e-12)


def test_smooth_matches_the_cli(tmp_path, cli):
    v, f = torus(noise=0.02, seed=5)
    write_obj(tmp_path / "t.obj", v, f)
    run(cli, "smooth", [tmp_path / "t.obj", "-o", tmp_path / "s.ply", "--iterations", "2"])
    from_cli = curvest.read(tmp_path / "s.ply")
    s = curvest.smooth(v, f, iterations=2, threads=2)
    assert same_bits(s.vertices, from_cli.vertices)
    assert np.array_equal(s.faces, f)
    assert np.array_equal(from_cli.faces, f)
    assert s.filtered_normals.shape == f.shape
    assert s.report["range_scale"] > 0.0  # a noisy mesh: the normals scatter
    assert s.report["fixed_vertices"] == 0  # a closed torus has no boundary


def test_normals_and_smooth_reject_bad_input():
    v, f = torus(nu=12, nv=6)
    with pytest.raises(ValueError, match="loss"):
        curvest.normals(v, f, loss="nope")
    with pytest.raises(ValueError, match="rings"):
        curvest.normals(v, f, rings=0)
    bad = v.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="vertices"):
        curvest.normals(bad, f)
    with pytest.raises(ValueError, match=r"faces\[0, 2\] is 72, outside"):
        curvest.smooth(v, np.array([[0, 1, len(v)]]))
    with pytest.raises(ValueError, match="iterations"):
        curvest.smooth(v, f, vertex_iterations=0)


def test_inconsistent_winding_is_oriented_as_the_cli_does(tmp_path, cli):
    v, f = torus(nu=30, nv=15, noise=0.01, seed=2)
    g = shuffled(f, 0.4, seed=7)
    write_obj(tmp_path / "s.obj", v, g)
    run_cli(cli, [tmp_path / "s.obj", "-o", tmp_path / "s.csv"])
    r = curvest.estimate(v, g)
    assert_matches_csv(r, read_csv(tmp_path / "s.csv"))
    # orienting the shuffled torus gives back the consistently wound one, face for face
    whole = curvest.estimate(v, f)
    for name in ("k1", "k2", "mean", "gauss"):
        assert same_bits(r[name], whole[name]), name
    run_cli(cli, [tmp_path / "s.obj", "-o", tmp_path / "k.csv", "--keep-orientation"])
    k = curvest.estimate(v, g, keep_orientation=True)
    assert_matches_csv(k, read_csv(tmp_path / "k.csv"))


def test_cloud_normal_methods_and_outliers_match_the_cli(tmp_path, cli):
    v, _ = torus(nu=40, nv=20, noise=0.003, seed=8)
    # five stray points half a tube radius off the surface
    rng = np.random.default_rng(9)
    picks = rng.choice(len(v), 5, replace=False)
    radial = v[picks] - np.c_[2 * np.cos(np.arctan2(v[picks, 1], v[picks, 0])),
                              2 * np.sin(np.arctan2(v[picks, 1], v[picks, 0])), np.zeros(5)]
    stray = v[picks] + 0.5 * radial / np.linalg.norm(radial, axis=1, keepdims=True)
    pts = np.vstack([v, stray])
    write_xyz(tmp_path / "c.xyz", pts)
    run_cli(cli, [tmp_path / "c.xyz", "-o", tmp_path / "j.csv"])
    j = curvest.estimate(pts)
    assert_matches_csv(j, read_csv(tmp_path / "j.csv"))
    # the stage that marks outliers runs in both (how many strays the jet normals catch is the
    # cloud normals' accuracy, not the binding's)
    assert (j.status == "outlier").any()
    run_cli(cli, [tmp_path / "c.xyz", "-o", tmp_path / "p.csv", "--cloud-normals", "pca"])
    p = curvest.estimate(pts, cloud_normals="pca")
    assert_matches_csv(p, read_csv(tmp_path / "p.csv"))
    with pytest.raises(ValueError, match="mesh"):
        curvest.estimate(v, np.array([[0, 1, 2]]), cloud_normals="pca")
