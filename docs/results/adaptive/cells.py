"""Per-cell comparison of m-est-adaptive against every other method in an accuracy-bench
records.csv (mean over seeds): python3 cells.py records.csv"""
import csv, sys, collections
rows = list(csv.DictReader(open(sys.argv[1])))
cells = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows:
    key = (r["suite"], r["surface"], r["tessellation"], r["target_faces"], r["noise"])
    cells[key][r["method"]].append(r)
def mean(rs, m):
    v = [float(r[m]) for r in rs if r[m] not in ("", "NaN")]
    return sum(v) / len(v) if v else float("nan")
won = collections.Counter(); tot = collections.Counter(); ratios = []
print("| suite | surface | tess | faces | noise | metric | adaptive | best other | ratio | fixed | one-ring |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for key in sorted(cells):
    ms = cells[key]
    if "m-est-adaptive" not in ms: continue
    ta, tf = mean(ms["m-est-adaptive"], "seconds"), mean(ms["m-est-fixed"], "seconds")
    if tf > 0: ratios.append(ta / tf)
    for metric in ("rms_H", "rms_k1", "p99_abs_dH"):
        a = mean(ms["m-est-adaptive"], metric)
        others = {m: mean(rs, metric) for m, rs in ms.items() if m != "m-est-adaptive"}
        best = min(others, key=lambda m: others[m])
        tot[metric] += 1; w = a <= others[best]; won[metric] += w
        print(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {key[4]} | {metric} | {a:.4g} | {others[best]:.4g} ({best}) | {a/others[best]:.2f} {'won' if w else 'LOST'} | {others.get('m-est-fixed', float('nan')):.4g} | {others.get('one-ring', float('nan')):.4g} |")
print()
for m in tot: print(f"{m}: won {won[m]} of {tot[m]} cells")
ratios.sort()
print(f"time adaptive/fixed: median {ratios[len(ratios)//2]:.2f}, min {ratios[0]:.2f}, max {ratios[-1]:.2f}")
