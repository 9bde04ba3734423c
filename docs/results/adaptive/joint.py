"""Reads a joint_fit run (examples/joint_fit.rs) against records-hybrid.csv.

Usage: python3 joint.py joint-robust.csv [x]
Prints the number of cells whose best method (of all in records-hybrid.csv) is matched by the
fixed fit, the adaptive support and the joint model at 3.0 h, the geometric means of RMS H of
the joint and plain fits at 3.0 h against each other and the library's fixed fit (regular
meshes of the noise suite, then the tessellations; the exact clean cylinder left out), and
with x every cell's figures.
"""
import csv,sys
rows=list(csv.DictReader(open(sys.argv[1])))
rec={}
for r in csv.DictReader(open('/work/main/docs/results/adaptive/records-hybrid.csv')):
    k=(r['surface'],r['tessellation'],r['target_faces'],float(r['noise']))
    rec.setdefault(k,{})[r['method']]=float(r['rms_H'])
F=['1.5','2.25','3','3.375','4.5']
n=0; w_fixed=0; w_j3=0; w_jbest=0; w_ad=0
out=[]
import math
for r in rows:
    k=(r['surface'],r['tess'],r['faces'],float(r['noise']))
    if k not in rec: continue
    m=rec[k]; n+=1
    best_all=min(v for kk,v in m.items())
    best_name=min(m,key=m.get)
    fx=m['m-est-fixed']; ad=m['m-est-adaptive']
    p3=float(r['plain3']); j3=float(r['joint3'])
    jb=min(float(r['joint'+f]) for f in F)
    tie=lambda a,b: a<=b*1.0 or (a<1e-12 and b<1e-12)
    w_j3+= tie(j3,best_all); w_fixed+= tie(fx,best_all); w_ad+=tie(ad,best_all)
    out.append((k, fx, p3, j3, jb, ad, best_all, best_name))
print(f"cells {n}: best-of-all won by m-est-fixed {w_fixed}, adaptive {w_ad}, joint@3 {w_j3}")
g=lambda xs: math.exp(sum(math.log(x) for x in xs)/len(xs))
for suite in ['regular','irr']:
    sel=[o for o in out if (o[0][1]=='regular')==(suite=='regular') and o[1]>1e-12]
    print(suite, len(sel), "geomean joint3/plain3 %.3f, joint3/m-est-fixed %.3f, plain3/m-est-fixed %.3f, joint3/adaptive %.3f" % (
        g([o[3]/o[2] for o in sel]), g([o[3]/o[1] for o in sel]), g([o[2]/o[1] for o in sel]), g([o[3]/o[5] for o in sel])))
if len(sys.argv)>2:
    for o in out:
        k=o[0]
        print(f"{k[0]:13s} {k[1]:11s} {k[2]:>4s} {k[3]:5.2f}  fixed {o[1]:.3e} plain3 {o[2]:.3e} joint3 {o[3]:.3e} ({o[3]/o[1]:.2f}x) jbest {o[4]:.3e} adapt {o[5]:.3e} best {o[6]:.3e} {o[7]}")
