"""Cells won by the adaptive support with the plain and with the joint model (session 10).

Usage: python3 joint_cells.py records-basis.csv records-joint.csv [x] [nofj]   (flags in any order;
  records-refit.csv, the session-11 refit run, reads the same way as records-joint.csv)
  records-basis.csv  an AD_ONLY run (adaptive, fixed, one-ring) with the plain model;
  records-joint.csv  the same with AD_JOINT=1 AD_FJOINT=1 (both supports on the joint model).
Every other method comes from records-hybrid.csv (session 9, same meshes and normals). A cell
is won when the adaptive support is at or below the best other method (both below 1e-12 counts
as a tie: exact to rounding). The others include the fixed plain fit and, unless `nofj` is
given, the fixed joint fit. With `x` the cells the joint adaptive support loses are listed.
"""
import csv, math, sys, collections
def load(p):
    d=collections.defaultdict(dict)
    for r in csv.DictReader(open(p)):
        k=(r['suite'],r['surface'],r['tessellation'],r['target_faces'],float(r['noise']))
        for m in ['rms_H','rms_k1','p99_abs_dH']:
            d[k].setdefault(m,{})[r['method']]=float(r[m]) if r[m] not in ('','NaN') else float('nan')
    return d
import os
base=load(os.path.join(os.path.dirname(os.path.abspath(__file__)), 'records-hybrid.csv'))
plain=load(sys.argv[1]); joint=load(sys.argv[2])
for metric in ['rms_H','rms_k1','p99_abs_dH']:
    won={'old':0,'plain':0,'joint':0}; n=0
    lost_joint=[]
    ratios={'plain':[], 'joint':[]}
    for k in base:
        others={m:v for m,v in base[k][metric].items() if not m.startswith('m-est')}
        others['m-est-fixed']=plain[k][metric]['m-est-fixed']
        if 'nofj' not in sys.argv[3:]: others['m-est-fixed-joint']=joint[k][metric]['m-est-fixed']
        b=min(others.values()); bn=min(others,key=others.get)
        n+=1
        tie=lambda a: a<=b or (a<1e-12 and b<1e-12)
        old=base[k][metric]['m-est-adaptive']; pa=plain[k][metric]['m-est-adaptive']; ja=joint[k][metric]['m-est-adaptive']
        won['old']+=tie(old); won['plain']+=tie(pa); won['joint']+=tie(ja)
        if b>1e-12:
            ratios['plain'].append(pa/old); ratios['joint'].append(ja/pa)
        if not tie(ja): lost_joint.append((k,ja/b,bn,pa/b))
    g=lambda xs: math.exp(sum(math.log(x) for x in xs)/len(xs))
    print(f"{metric}: cells {n}; adaptive won: session-9 {won['old']}, plain+basis {won['plain']}, joint {won['joint']}; geomean plain-basis/old {g(ratios['plain']):.3f}, joint/plain {g(ratios['joint']):.3f}")
    if metric=='rms_H' and 'x' in sys.argv[3:]:
        for k,r,bn,rp in sorted(lost_joint,key=lambda x:-x[1]):
            print(f"   {k[1]:13s} {k[2]:11s} {k[3]:>4s} {k[4]:5.2f} joint {r:5.2f}x  (plain {rp:5.2f}x) vs {bn}")
