#!/usr/bin/env python3
"""The tables of docs/accuracy.md, from bench runs' summary.csv files (plain or gzipped).

Usage: python3 docs/results/tables.py [--metric rms_H] SUMMARY_CSV [SUMMARY_CSV ...]

Rows of several files are pooled (a run of curvest's methods and a run of the peers with
`bench accuracy --methods oracle --peers DIR` on the same configuration). For every suite it
prints, per surface and condition, the default method's (`m-estimation`) mean over seeds and
its ratio to the best other curvest method and to the best peer (libigl-*, meshlab-*), as two
markdown matrices (rows: surface and tessellation; columns: the suite's condition), and a line
with the counts of cells the default wins (ratio <= 1), the geometric-mean ratio and the worst
cell. A cell where a method has no value (no evaluated vertex) leaves that method out.
"""
import csv
import gzip
import math
import sys
from collections import defaultdict

DEFAULT = "m-estimation"
PEER_PREFIXES = ("libigl-", "meshlab-")


def is_peer(m):
    return m.startswith(PEER_PREFIXES)


def load(paths, metric):
    cells = defaultdict(dict)
    order = []
    for path in paths:
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "rt") as fh:
            for r in csv.DictReader(fh):
                if r["metric"] != metric or r["mean"] == "" or r["method"] == "oracle":
                    continue
                key = (r["suite"], r["surface"], r["tessellation"], r["target_faces"], r["noise"], r["reduction"])
                if key not in cells:
                    order.append(key)
                cells[key][r["method"]] = float(r["mean"])
    return cells, order


def column(key):
    suite, _, tess, faces, noise, red = key
    if suite in ("noise", "density"):
        return f"{float(noise) * 100:g}%"
    if suite == "tessellation":
        return faces
    return f"-{float(red) * 100:g}%"


def row(key):
    suite, surface, tess = key[:3]
    return surface if suite in ("noise", "reduced") else f"{surface} {tess}"


def fmt(x):
    return "-" if x is None else f"{x:.2g}" if x < 10 else f"{x:.0f}"


def main():
    args = sys.argv[1:]
    metric = "rms_H"
    if args and args[0] == "--metric":
        metric, args = args[1], args[2:]
    cells, order = load(args, metric)
    suites = []
    for k in order:
        if k[0] not in suites:
            suites.append(k[0])
    for suite in suites:
        keys = [k for k in order if k[0] == suite]
        cols, rows = [], []
        for k in keys:
            if column(k) not in cols:
                cols.append(column(k))
            if row(k) not in rows:
                rows.append(row(k))
        for against, pick in (("the best other curvest method", lambda m: not is_peer(m) and m != DEFAULT),
                              ("the best peer", is_peer)):
            table = {}
            logs, won, n, worst = [], 0, 0, (0.0, "")
            for k in keys:
                c = cells[k]
                d = c.get(DEFAULT)
                others = [(v, m) for m, v in c.items() if pick(m)]
                if d is None or not others:
                    continue
                best, who = min(others)
                n += 1
                if best > 0:
                    r = d / best
                elif d == 0:
                    r = 1.0
                else:
                    r = math.inf
                won += r <= 1.0
                if math.isfinite(r) and r > 0:
                    logs.append(math.log(r))
                if r > worst[0]:
                    worst = (r, f"{row(k)} {column(k)} ({who} {best:.3g} against {d:.3g})")
                table[(row(k), column(k))] = r
            if n == 0:
                continue
            print(f"\n**{suite}**, RMS of {metric[4:]}: the default's ratio to {against}\n")
            print("| | " + " | ".join(cols) + " |")
            print("|---|" + "---:|" * len(cols))
            for r in rows:
                print(f"| {r} | " + " | ".join(fmt(table.get((r, c))) for c in cols) + " |")
            g = math.exp(sum(logs) / len(logs)) if logs else float("nan")
            print(f"\nAt or below {against} in {won} of {n} cells; geometric-mean ratio {g:.2f}; "
                  f"worst {worst[0]:.2f}: {worst[1]}.")


if __name__ == "__main__":
    main()
