"""Which cells of an accuracy-bench records.csv no choice of one support radius can win:
the robust fit at the fixed radii m-estimation+f1.5, +f2.25, m-estimation (3.0), +f4.5, +f6.75
against every method that is not a robust-fit variant, per suite and noise level or tessellation.
Usage: python3 reach.py records-radii.csv [rms_H|rms_k1|p99_abs_dH]"""
import csv, sys, collections
rows = list(csv.DictReader(open(sys.argv[1])))
cells = collections.defaultdict(lambda: collections.defaultdict(list))
for r in rows:
    cells[(r["suite"], r["surface"], r["tessellation"], r["target_faces"], r["noise"])][r["method"]].append(r)
def mean(rs, m):
    v = [float(r[m]) for r in rs if r[m] not in ("", "NaN")]
    return sum(v) / len(v) if v else float("nan")
fam = ["m-estimation+f1.5","m-estimation+f2.25","m-estimation","m-estimation+f4.5","m-estimation+f6.75"]
lab = {"m-estimation+f1.5":"1.5","m-estimation+f2.25":"2.25","m-estimation":"3.0","m-estimation+f4.5":"4.5","m-estimation+f6.75":"6.75"}
metric = sys.argv[2] if len(sys.argv)>2 else "rms_H"
out=collections.defaultdict(list); reach=collections.Counter(); tot=collections.Counter()
for key in sorted(cells):
    ms=cells[key]
    nonm={m:mean(rs,metric) for m,rs in ms.items() if not m.startswith("m-estimation")}
    nonm={m:v for m,v in nonm.items() if v==v}
    if not nonm: continue
    bn=min(nonm,key=nonm.get)
    fv={m:mean(ms[m],metric) for m in fam}
    fb=min(fv,key=fv.get)
    grp=(key[0], key[4] if key[0]=="noise" else key[2])
    tot[grp]+=1
    ok = fv[fb] <= nonm[bn]
    reach[grp]+=ok
    if not ok: out[grp].append(f"{key[1]}{'' if key[0]=='noise' else ' '+key[3]} {fv[fb]/nonm[bn]:.2f}x ({bn})")
for g in sorted(tot):
    print(f"{g[0]:12s} {g[1]:12s} reachable {reach[g]}/{tot[g]}; not: " + "; ".join(out[g]))
