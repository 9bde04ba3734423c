"""Cell-by-cell comparison of one method against every other over several seeds, paired by seed.

Usage: python3 seeds.py records.csv [METHOD] [METRIC] [OTHER_RECORDS.csv]
  METHOD  the method judged (default m-est-adaptive); METRIC rms_H (default), rms_k1, p99_abs_dH;
  OTHER_RECORDS  a second records.csv whose METHOD rows replace those of the first (for an
  AD_ONLY=1 run of a variant against the same seeds of the other methods).

For each cell (suite, surface, tessellation, faces, noise) the best other method is the one of
least mean metric over the seeds. With d_s the method's metric minus the best other's on seed
s, the cell is
  won   when mean(d) <= 0,
  tied  when 0 < mean(d) <= 2 se(d), se(d) = sd(d) / sqrt(n) (not distinguishable from 0 with n
        seeds), or with one seed when both values are below 1e-12 (both exact to rounding),
  lost  otherwise; the ratio of means is printed for the cells not won.
"""
import csv, sys, math, collections

path = sys.argv[1]
method = sys.argv[2] if len(sys.argv) > 2 else "m-est-adaptive"
metric = sys.argv[3] if len(sys.argv) > 3 else "rms_H"
variant = sys.argv[4] if len(sys.argv) > 4 else None

cells = collections.defaultdict(lambda: collections.defaultdict(dict))
def load(p, keep):
    for r in csv.DictReader(open(p)):
        if not keep(r["method"]) or r[metric] in ("", "NaN"):
            continue
        k = (r["suite"], r["surface"], r["tessellation"], r["target_faces"], r["noise"])
        cells[k][r["method"]][r["seed"]] = float(r[metric])
load(path, (lambda m: m != method) if variant else (lambda m: True))
if variant:
    load(variant, lambda m: m == method)

count = collections.Counter()
lines = []
for k in sorted(cells):
    ms = cells[k]
    if method not in ms:
        continue
    mine = ms[method]
    others = {m: v for m, v in ms.items() if m != method and set(v) >= set(mine)}
    if not others:
        continue
    mean = lambda v: sum(v[s] for s in mine) / len(mine)
    best = min(others, key=lambda m: mean(others[m]))
    d = [mine[s] - others[best][s] for s in mine]
    n = len(d)
    md = sum(d) / n
    se = math.sqrt(sum((x - md) ** 2 for x in d) / (n - 1) / n) if n > 1 else 0.0
    a, b = mean(mine), mean(others[best])
    if md <= 0:
        verdict = "won"
    elif (n > 1 and md <= 2 * se) or (n == 1 and a < 1e-12 and b < 1e-12):
        verdict = "tied"
    else:
        verdict = "lost"
    group = (k[0], k[4] if k[0] == "noise" else k[2])
    count[(k[0], verdict)] += 1
    if verdict != "won":
        lines.append(f"{verdict:4} {' '.join(k[1:])}: {a:.4g} against {best} {b:.4g} ({a / b:.3f}x, "
                     f"paired difference {md:.3g} +- {se:.2g}, {n} seeds)")
for suite in ("noise", "tessellation"):
    tot = sum(v for (s, _), v in count.items() if s == suite)
    if tot:
        print(f"{suite}: {tot} cells, won {count[(suite, 'won')]}, tied {count[(suite, 'tied')]}, "
              f"lost {count[(suite, 'lost')]} ({metric})")
for l in lines:
    print(l)
