import csv, collections, statistics, sys
rows=list(csv.DictReader(open(sys.argv[1])))
metric=sys.argv[2] if len(sys.argv)>2 else 'rms_h'
cells=collections.defaultdict(dict)
for r in rows:
    if r['metric']!=metric or r['mean']=='': continue
    key=(r['suite'],r['surface'],r['tessellation'],r['target_faces'],r['noise'],r['reduction'])
    cells[key][r['method']]=float(r['mean'])
for suite in ['noise','tessellation','reduced']:
    ks=[k for k in cells if k[0]==suite]
    wins=collections.Counter(); ratio=[]; ratio_or=[]
    per_surface=collections.defaultdict(lambda:[0,0])
    for k in ks:
        c=cells[k]
        if 'm-estimation' not in c: continue
        best=min(c,key=c.get); wins[best]+=1
        bv=c[best]
        if bv>0: ratio.append(c['m-estimation']/bv)
        if c.get('one-ring',0)>0: ratio_or.append(c['m-estimation']/c['one-ring'])
        per_surface[k[1]][0]+=1; per_surface[k[1]][1]+= (best=='m-estimation')
    print(f"== {suite} ({metric}): {len(ks)} cells; best counts: {dict(wins.most_common())}")
    if ratio:
        print(f"   m-est/best: median {statistics.median(ratio):.2f}, max {max(ratio):.3g}; m-est/one-ring median {statistics.median(ratio_or):.2f}")
    print("   m-est wins per surface:", {s:f"{v[1]}/{v[0]}" for s,v in per_surface.items()})
# noise suite: by level ranges
print()
for lo,hi,label in [(0,0,'0%'),(0.0025,0.01,'0.25-1%'),(0.0125,0.03,'1.25-3%'),(0.0325,0.05,'3.25-5%'),(0.1,0.1,'10%'),(0.2,0.2,'20%')]:
    ks=[k for k in cells if k[0]=="noise" and lo-1e-9<=float(k[4])<=hi+1e-9 and "m-estimation" in cells[k]]
    w=sum(1 for k in ks if min(cells[k],key=cells[k].get)=='m-estimation')
    rs=[cells[k]['m-estimation']/min(cells[k].values()) for k in ks if min(cells[k].values())>0]
    ro=[cells[k]['m-estimation']/cells[k]['one-ring'] for k in ks]
    print(f"noise {label}: m-est best in {w}/{len(ks)}; m-est/best median {statistics.median(rs):.2f} max {max(rs):.3g}; m-est/one-ring median {statistics.median(ro):.2f}")
