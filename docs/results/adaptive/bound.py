"""Classify the cells of a per-vertex bound run (adaptive_compare bound OUT.csv).

Usage: python3 bound.py bound-mid.csv records-mid.csv [rms_H|rms_k1]

Each cell's best other method is the best of the bound file's other methods and the fixed
robust fit of records-mid.csv. A cell is "won" when the adaptive support is at or below it,
"rule" when the per-vertex hindsight bound is at or below it but the adaptive support is not
(a choice of support exists that wins; the rule does not find it), and "bound" when even the
bound is above it (no choice of support among the bound's fits can win the cell).
"""
import csv
import sys

bound_path, records_path = sys.argv[1], sys.argv[2]
metric = sys.argv[3] if len(sys.argv) > 3 else "rms_H"
short = "rms_H" if metric == "rms_H" else "rms_k1"
fixed = {}
for r in csv.DictReader(open(records_path)):
    if r["method"] == "m-est-fixed":
        key = (r["surface"], r["tessellation"], r["target_faces"], float(r["noise"]))
        fixed[key] = float(r[metric])
classes = {"won": [], "rule": [], "bound": []}
for r in csv.DictReader(open(bound_path)):
    key = (r["surface"], r["tessellation"], r["faces"], float(r["noise"]))
    other_col = "other_rms_H" if short == "rms_H" else "other_rms_k1"
    name_col = "best_other" if short == "rms_H" else "other_k1"
    other, name = float(r[other_col]), r[name_col]
    if key in fixed and fixed[key] < other:
        other, name = fixed[key], "m-est-fixed"
    a = float(r["adaptive_" + short])
    b = float(r["bound_" + short])
    c = "won" if a <= other else ("rule" if b <= other else "bound")
    classes[c].append((key, a / other, b / other, name))
for c in ("won", "rule", "bound"):
    print(f"{c}: {len(classes[c])}")
    if c == "won":
        continue
    for key, ra, rb, name in sorted(classes[c], key=lambda x: -x[2]):
        s, t, f, n = key
        print(f"  {s:14s} {t:12s} {f:>5s} {n * 100:4.1f}%  adaptive {ra:5.2f}x  bound {rb:5.2f}x  ({name})")
