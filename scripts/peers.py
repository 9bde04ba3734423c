#!/usr/bin/env python3
"""Runs other tools' curvature estimators on the accuracy bench's meshes.

Usage:
    curvest bench export --out DIR [--suite S] [--quick]   # writes DIR/meshes
    python3 scripts/peers.py DIR                            # writes DIR/peers/NAME/KEY.csv
    curvest bench accuracy --out OUT --peers DIR [...]      # scores them beside curvest

Peers (installed from PyPI: `pip install libigl pymeshlab numpy`):
  * libigl-k2, libigl-k5: `igl.principal_curvature` (quadric fit over the 2-ring and the
    5-ring, libigl's default neighbourhood kind; 5 is libigl's default radius);
  * meshlab-sdq: MeshLab's "Scale Dependent Quadric Fitting"
    (`compute_curvature_principal_directions_per_vertex`) at its default scale.

Each writes `k1,k2,d1x,d1y,d1z,d2x,d2y,d2z` per vertex, in the output contract's sign
convention (a sphere with outward normals has k1 = k2 = +1/R): every peer is run once on a unit
icosphere first, and its values are negated if its mean curvature there is negative. A vertex
a tool cannot estimate, or for which it returns a non-finite value, gets empty fields.
The bench's metrics then score every peer on the same vertices as curvest's methods.
"""
import csv
import math
import os
import sys
import time

import numpy as np


def read_off(path):
    with open(path) as f:
        assert f.readline().strip() == "OFF", path
        nv, nf, _ = map(int, f.readline().split())
        v = np.array([list(map(float, f.readline().split())) for _ in range(nv)], dtype=np.float64)
        faces = np.array([list(map(int, f.readline().split()))[1:4] for _ in range(nf)], dtype=np.int64)
    return v.reshape(-1, 3), faces.reshape(-1, 3)


def libigl(k):
    import igl

    def run(v, f, path):
        pd1, pd2, pv1, pv2, _bad = igl.principal_curvature(v, f, radius=k, useKring=True)
        return np.asarray(pv1), np.asarray(pv2), np.asarray(pd1), np.asarray(pd2)

    return run


def meshlab_sdq(v, f, path):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f.astype(np.int32)))
    out = {}
    for which in ("Max Curvature", "Min Curvature"):
        ms.compute_curvature_principal_directions_per_vertex(
            method="Scale Dependent Quadric Fitting", curvcolormethod=which, autoclean=False
        )
        out[which] = np.array(ms.current_mesh().vertex_scalar_array())
    m = ms.current_mesh()
    d1 = np.array(m.vertex_curvature_principal_dir1_matrix())
    d2 = np.array(m.vertex_curvature_principal_dir2_matrix())
    if m.vertex_number() != len(v):
        raise RuntimeError(f"{path}: MeshLab changed the vertex count")
    return out["Max Curvature"], out["Min Curvature"], d1, d2


# peers whose native code can crash the interpreter: run in a child process
ISOLATED = {"meshlab-sdq"}

PEERS = {
    "libigl-k2": libigl(2),
    "libigl-k5": libigl(5),
    "meshlab-sdq": meshlab_sdq,
}


def icosphere(level=3):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, dtype=float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        cache, nf = {}, []
        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                cache[key] = len(v) - 1
            return cache[key]
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(v), np.array(f, dtype=np.int64)


def sign_of(run):
    """+1 if the peer gives positive mean curvature on a unit sphere wound outward, else -1."""
    v, f = icosphere()
    k1, k2, _, _ = run(v, f, "icosphere")
    h = np.nanmedian(0.5 * (np.asarray(k1) + np.asarray(k2)))
    return 1.0 if h > 0 else -1.0


def write(path, k1, k2, d1, d2):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["k1", "k2", "d1x", "d1y", "d1z", "d2x", "d2y", "d2z"])
        for i in range(len(k1)):
            a, b = float(k1[i]), float(k2[i])
            if not (math.isfinite(a) and math.isfinite(b)):
                w.writerow([""] * 8)
                continue
            if a < b:
                a, b = b, a
                p, q = d2[i], d1[i]
            else:
                p, q = d1[i], d2[i]
            w.writerow([repr(a), repr(b)] + [repr(float(x)) for x in p] + [repr(float(x)) for x in q])
    os.replace(tmp, path)


def run_isolated(run, v, f, key):
    """Runs `run` in a child process, so that a tool that crashes the interpreter (MeshLab
    aborts with a double free on some small open meshes) loses that mesh only."""
    import concurrent.futures as cf
    import multiprocessing as mp

    global _POOL
    if _POOL is None:
        _POOL = cf.ProcessPoolExecutor(max_workers=1, mp_context=mp.get_context("fork"))
    try:
        return _POOL.submit(run, v, f, key).result()
    except cf.process.BrokenProcessPool:
        _POOL = None
        raise RuntimeError("the tool crashed on this mesh")


_POOL = None


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    root = sys.argv[1]
    with open(os.path.join(root, "meshes", "manifest.csv")) as fh:
        keys = [row["key"] for row in csv.DictReader(fh)]
    for name, run in PEERS.items():
        sign = sign_of(run)
        out = os.path.join(root, "peers", name)
        os.makedirs(out, exist_ok=True)
        start, failed = time.time(), 0
        for key in keys:
            target = os.path.join(out, key + ".csv")
            if os.path.exists(target):
                continue
            v, f = read_off(os.path.join(root, "meshes", key + ".off"))
            try:
                k1, k2, d1, d2 = run_isolated(run, v, f, key) if name in ISOLATED else run(v, f, key)
            except Exception as e:  # a tool that fails on a mesh leaves the file out
                print(f"{name}: {key}: {e}", file=sys.stderr)
                failed += 1
                continue
            k1, k2 = sign * np.asarray(k1, float), sign * np.asarray(k2, float)
            write(target, k1, k2, np.asarray(d1, float), np.asarray(d2, float))
        print(f"{name}: {len(keys)} meshes in {time.time() - start:.1f} s, sign {sign:+.0f}, {failed} failed")


if __name__ == "__main__":
    main()
