"""Curvature of a large point cloud on a local Dask cluster, tile by tile, with halos.

NOT RUN IN CI: at the default 10M points it takes about 42 minutes on a 2-core machine with the
release build, the single-machine check included, and 9 GB for that check (docs/scaling.md).
Run it by hand:

    pip install ./python "dask[distributed]"
    python examples/python/dask_tiles.py --points 10000000 --workers 2 --tiles 8

What it does (the default method, m-estimation with the adaptive support):
1. makes a cloud of ``--points`` points, uniformly random on the height field
   z = A sin(x) cos(y) over [0, L]^2, with its analytic unit normals (given normals: tiles
   need them, since computed normals are oriented over the whole cloud), and stores it as
   .npy files that every worker memory-maps (a stand-in for a shared file system or object
   store);
2. cuts the (x, y) square into ``--tiles`` x ``--tiles`` cells; a task reads the points of
   its cell (the core) plus every point within a width W of the cell (the cell grown by W in
   x and y: a superset of the points within W in 3-D), in global order;
3. pass 1, the surface statistics: each task returns its core's spacings
   (``curvest.tile_spacings``, the mean distance to the 6 nearest; W only has to hold the 6
   nearest), and ``curvest.stats_from_spacings`` takes their median, which the adaptive
   support's spacing floor is a fraction of;
4. pass 2, the estimate: each task calls ``curvest.estimate_tile`` with those statistics; a
   task whose core needs a wider halo fails with the width it needs (in both passes), and is
   submitted again with that width;
5. checks a random sample of points against ``curvest.estimate`` on the whole cloud in one
   process (bitwise), unless ``--no-check``;
6. prints the throughput (points per second of wall time, and per worker) and the peak
   resident memory of the workers.

``--support fixed`` runs the thesis's fixed support instead (one pass: it reads no
whole-surface statistic).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import resource
import tempfile
import time

import numpy as np

import curvest

A = 0.3  # height of the waves; the surface's curvature is up to A = 0.3


def make_cloud(n: int, side: float, seed: int, folder: pathlib.Path) -> None:
    """The cloud and its normals as folder/{x,y,z,nx,ny,nz}.npy."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, side, n)
    y = rng.uniform(0, side, n)
    z = A * np.sin(x) * np.cos(y)
    # normal of z = f(x, y): (-f_x, -f_y, 1) / |...|
    fx = A * np.cos(x) * np.cos(y)
    fy = -A * np.sin(x) * np.sin(y)
    norm = np.sqrt(fx * fx + fy * fy + 1)
    for name, arr in (("x", x), ("y", y), ("z", z), ("nx", -fx / norm), ("ny", -fy / norm),
                      ("nz", 1 / norm)):
        np.save(folder / f"{name}.npy", arr)


def load(folder: pathlib.Path, names: str = "x y z nx ny nz") -> dict:
    return {k: np.load(folder / f"{k}.npy", mmap_mode="r") for k in names.split()}


def grown_cell(folder: str, cell: tuple, halo: float):
    """The points of `cell` = (x0, x1, y0, y1) grown by `halo`, in global order, and the tile
    indices of the cell's own points."""
    x0, x1, y0, y1 = cell
    d = load(pathlib.Path(folder))
    x, y = d["x"], d["y"]
    inside = np.flatnonzero((x >= x0 - halo) & (x < x1 + halo) & (y >= y0 - halo) & (y < y1 + halo))
    tx, ty = x[inside], y[inside]
    core = np.flatnonzero((tx >= x0) & (tx < x1) & (ty >= y0) & (ty < y1))
    v = np.stack([tx, ty, d["z"][inside]], axis=1)
    n = np.stack([d["nx"][inside], d["ny"][inside], d["nz"][inside]], axis=1)
    return inside, core, v, n


def needed_width(e: ValueError) -> float:
    """The width a refused tile names ("... at least W")."""
    msg = str(e)
    if "at least" not in msg:
        raise e
    return float(msg.rsplit("at least", 1)[1].split()[0])


def spacing_task(folder: str, cell: tuple, halo: float, threads: int) -> dict:
    """Pass 1: the spacings of the core of `cell`."""
    inside, core, v, _ = grown_cell(folder, cell, halo)
    try:
        h = curvest.tile_spacings(v, core, halo=halo, threads=threads)
    except ValueError as e:
        return {"retry": needed_width(e)}
    return {"h": h, "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def tile_task(folder: str, cell: tuple, halo: float, threads: int, support: str,
              stats) -> dict:
    """Pass 2: the core of `cell` and its halo, estimated."""
    inside, core, v, n = grown_cell(folder, cell, halo)
    t = time.perf_counter()
    try:
        r = curvest.estimate_tile(v, core, normals=n, halo=halo, threads=threads,
                                  support=support, stats=stats)
    except ValueError as e:
        return {"retry": needed_width(e)}
    return {
        "global": inside[core],
        "k1": r.k1,
        "k2": r.k2,
        "core": len(core),
        "tile": len(inside),
        "seconds": time.perf_counter() - t,
        "needed_halo": r.needed_halo,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def run_all(client, fn, cells, halo: float, *args) -> tuple:
    """Submits `fn(folder, cell, halo, *args)` per cell, resubmits refused cells with the
    width they name (1% more), and returns the results and the number of resubmissions."""
    from dask.distributed import as_completed

    futures = {client.submit(fn, c[0], c[1], halo, *args, pure=False): c for c in cells}
    pending = as_completed(list(futures))
    results, retries = [], 0
    for fut in pending:
        res = fut.result()
        cell = futures[fut]
        if "retry" in res:
            retries += 1
            new = client.submit(fn, cell[0], cell[1], res["retry"] * 1.01, *args, pure=False)
            futures[new] = cell
            pending.add(new)
            continue
        results.append(res)
    return results, retries


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=10_000_000)
    ap.add_argument("--tiles", type=int, default=8, help="cells per side")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1, help="rayon threads per task")
    ap.add_argument("--sample", type=int, default=2000, help="points checked")
    ap.add_argument("--no-check", action="store_true", help="skip the single-machine run")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--support", default="adaptive", choices=("adaptive", "fixed"))
    args = ap.parse_args()

    from dask.distributed import Client, LocalCluster

    # density: about 100 points per unit area, so the spacing is about 0.1 whatever the size
    rho = 100.0
    side = float(np.sqrt(args.points / rho))
    folder = pathlib.Path(tempfile.mkdtemp(prefix="curvest-dask-"))
    t0 = time.perf_counter()
    make_cloud(args.points, side, args.seed, folder)
    print(f"cloud: {args.points} points on [0, {side:.1f}]^2 in {time.perf_counter() - t0:.1f} s")
    # the mean distance to the k-th nearest of a uniform planar sample of density rho is about
    # sqrt(k / (pi rho)): 0.14 for k = 6 here
    d6 = np.sqrt(6 / (np.pi * rho))
    step = side / args.tiles
    cells = [(str(folder), (i * step, (i + 1) * step if i + 1 < args.tiles else side + 1,
                            j * step, (j + 1) * step if j + 1 < args.tiles else side + 1))
             for i in range(args.tiles) for j in range(args.tiles)]

    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                           memory_limit="auto")
    client = Client(cluster)
    t_all = time.perf_counter()
    stats = None
    if args.support == "adaptive":
        # pass 1: the 6 nearest, with room for the sparse spots
        t0 = time.perf_counter()
        parts, retries1 = run_all(client, spacing_task, cells, 2.5 * d6, args.threads)
        stats = curvest.stats_from_spacings(np.concatenate([p["h"] for p in parts]))
        pass1 = time.perf_counter() - t0
        print(f"pass 1 (statistics): {pass1:.1f} s, {retries1} resubmitted; median spacing "
              f"{stats['median_spacing']:.4f}; worker peak RSS "
              f"{max(p['max_rss_mb'] for p in parts):,.0f} MB")
        # the ladder's largest ball, 5.06 x the spacing raised to the median (up to twice the
        # median in sparse spots), and the pooled pass's 2-ring of the 6-nearest graph (two
        # steps of up to 3.5 x the median, a 6th nearest in a sparse spot)
        halo = (5.06 * 2 + 2 * 3.5) * stats["median_spacing"]
    else:
        # the fixed support: 3 x the mean 6-nearest distance, with room for the sparse spots
        halo = 3 * 2.5 * d6
    t0 = time.perf_counter()
    results, retries = run_all(client, tile_task, cells, halo, args.threads, args.support,
                               stats)
    pass2 = time.perf_counter() - t0
    wall = time.perf_counter() - t_all
    client.close()
    cluster.close()
    k1 = np.full(args.points, np.nan)
    k2 = np.full(args.points, np.nan)
    for res in results:
        k1[res["global"]] = res["k1"]
        k2[res["global"]] = res["k2"]

    cores = sum(s["core"] for s in results)
    tiles = sum(s["tile"] for s in results)
    assert cores == args.points, (cores, args.points)
    print(f"tiles: {len(results)} ({retries} resubmitted with a wider halo; halo {halo:.3f}, "
          f"largest needed {max(s['needed_halo'] for s in results):.3f}), halo points "
          f"{tiles / cores - 1:.1%} on top of the cores")
    print(f"distributed ({args.support}): {wall:.1f} s wall ({pass2:.1f} s pass 2), "
          f"{args.points / wall:,.0f} points/s ({args.points / wall / args.workers:,.0f} per "
          f"worker); task time median {np.median([s['seconds'] for s in results]):.1f} s; "
          f"worker peak RSS {max(s['max_rss_mb'] for s in results):,.0f} MB")

    if not args.no_check:
        d = load(folder)
        v = np.stack([d["x"], d["y"], d["z"]], axis=1)
        n = np.stack([d["nx"], d["ny"], d["nz"]], axis=1)
        t0 = time.perf_counter()
        whole = curvest.estimate(v, normals=n, threads=args.workers, support=args.support)
        single = time.perf_counter() - t0
        sample = np.random.default_rng(1).choice(args.points, args.sample, replace=False)
        for name, arr in (("k1", k1), ("k2", k2)):
            a, b = arr[sample], whole[name][sample]
            same = np.array_equal(np.isnan(a), np.isnan(b)) and np.array_equal(
                a[~np.isnan(a)].view(np.uint64), b[~np.isnan(b)].view(np.uint64))
            assert same, f"{name} differs from the single-machine run"
        print(f"single machine ({args.workers} threads): {single:.1f} s, "
              f"{args.points / single:,.0f} points/s; peak RSS "
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:,.0f} MB; "
              f"{args.sample} sampled points bitwise equal")
    for f in folder.iterdir():
        f.unlink()
    os.rmdir(folder)


if __name__ == "__main__":
    main()
