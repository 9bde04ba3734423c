"""The fixed fit's models on the full accuracy bench (session 11): joint and joint-refit against plain.

Usage: python3 docs/results/full-joint/models.py [SUMMARY_CSV [VARIANT ...]]. Reads
SUMMARY_CSV (default: summary.csv here; session 12's refit with its trust region:
docs/results/full-refit-trust/summary.csv, variant m-estimation+joint-refit) and
../full/summary.csv (every other method). summary.csv here: the plain and joint rows from
`curvest bench accuracy --methods m-estimation,m-estimation+joint,m-estimation+joint-refit`, the
joint-refit rows from the rerun of `--methods m-estimation,m-estimation+joint-refit` with the
final refit (its point cut), whose plain rows equal the first run's and ../full's (summary.md is
that rerun's). Per suite and metric: the geometric mean of
variant / plain over the cells (exact cells below 1e-12 left out), the cells better or worse by
more than 2%, the worst cell; and the RMS-of-H cells at or below every other method.
"""
import csv, math, collections, sys
def load(p):
    d=collections.defaultdict(dict)
    for r in csv.DictReader(open(p)):
        k=(r['suite'],r['surface'],r['tessellation'],r['target_faces'],r['noise'],r['reduction'])
        if r['mean'] not in ('','NaN'): d[(k,r['metric'])][r['method']]=float(r['mean'])
    return d
import os
here=os.path.dirname(os.path.abspath(__file__))
new=load(sys.argv[1] if len(sys.argv)>1 else os.path.join(here,'summary.csv'))
base=load(os.path.join(here,'..','full','summary.csv'))
for variant in sys.argv[2:] or ['m-estimation+joint','m-estimation+joint-refit']:
    print(variant)
    for suite in ['noise','tessellation','reduced']:
        out=[]
        for metric in ['rms_H','rms_k1','p99_abs_dH']:
            l=[];better=worse=0;worst=(0,None)
            for (k,m),v in new.items():
                if k[0]!=suite or m!=metric: continue
                p=v.get('m-estimation'); j=v.get(variant)
                if p is None or j is None or p<1e-12: continue
                r=j/p; l.append(math.log(r)); better+=r<0.98; worse+=r>1.02
                if r>worst[0]: worst=(r,k)
            out.append('%s %.3f (%d better, %d worse, worst %.2f %s)'%(metric,math.exp(sum(l)/len(l)),better,worse,worst[0],' '.join(worst[1][1:5])))
        # cells won in rms_H vs others from docs/results/full
        wonp=wonj=n=0
        for (k,m),v in new.items():
            if k[0]!=suite or m!='rms_H': continue
            others={mm:x for mm,x in base[(k,m)].items() if not mm.startswith('m-estimation')}
            if not others: continue
            b=min(others.values()); n+=1
            tie=lambda a: a<=b or (a<1e-12 and b<1e-12)
            wonp+=tie(v['m-estimation']); wonj+=tie(v[variant])
        print(' ',suite, '|', '; '.join(out), '| cells won RMS H plain %d, variant %d of %d'%(wonp,wonj,n))
