"""Planar-patch vertices of a clean CAD mesh (fandisk): truth k = 0. Groups them by graph
distance to the nearest crease vertex and reports mean |k1| x median edge per estimator CSV.
Usage: planar.py clean.off [noisy_out.off level seed] | planar.py report clean.off csv... |
planar.py rms clean.off csv... (RMS of k1 and k2 x median edge over the planar vertices at
distance 2 and 3, the planar vertices within 3 rings of a crease)
(docs/accuracy.md, "The local check"; the CSVs from `curvest estimate`)."""
import sys, math, random, collections
def read_off(p):
    t=open(p).read().split()
    assert t[0]=='OFF'; nv,nf=int(t[1]),int(t[2]); i=4
    V=[tuple(map(float,t[i+3*k:i+3*k+3])) for k in range(nv)]; i+=3*nv
    F=[]
    for k in range(nf):
        n=int(t[i]); F.append(tuple(map(int,t[i+1:i+1+n]))); i+=1+n
    return V,F
def sub(a,b): return (a[0]-b[0],a[1]-b[1],a[2]-b[2])
def cross(a,b): return (a[1]*b[2]-a[2]*b[1],a[2]*b[0]-a[0]*b[2],a[0]*b[1]-a[1]*b[0])
def norm(a): return math.sqrt(a[0]**2+a[1]**2+a[2]**2)
def unit(a): n=norm(a); return (a[0]/n,a[1]/n,a[2]/n)
def dot(a,b): return a[0]*b[0]+a[1]*b[1]+a[2]*b[2]
V,F=read_off(sys.argv[2] if sys.argv[1] in ('report','rms') else sys.argv[1])
fn=[unit(cross(sub(V[b],V[a]),sub(V[c],V[a]))) for a,b,c in F]
vf=collections.defaultdict(list); nb=collections.defaultdict(set)
for k,(a,b,c) in enumerate(F):
    for x in (a,b,c): vf[x].append(k)
    nb[a]|={b,c}; nb[b]|={a,c}; nb[c]|={a,b}
edges=sorted(norm(sub(V[a],V[b])) for a in nb for b in nb[a] if a<b); el=edges[len(edges)//2]
def spread(fs):
    m=unit(tuple(sum(fn[f][i] for f in fs) for i in range(3)))
    return max(math.degrees(math.acos(max(-1,min(1,dot(fn[f],m))))) for f in fs)
crease=[spread(vf[v])>20 for v in range(len(V))]
planar=[spread(vf[v]+[f for u in nb[v] for f in vf[u]])<0.5 for v in range(len(V))]
# graph distance to the nearest crease vertex
dist=[None]*len(V); q=collections.deque()
for v in range(len(V)):
    if crease[v]: dist[v]=0; q.append(v)
while q:
    v=q.popleft()
    for u in nb[v]:
        if dist[u] is None: dist[u]=dist[v]+1; q.append(u)
if sys.argv[1] not in ('report','rms'):
    if len(sys.argv)>2:
        out,level,seed=sys.argv[2],float(sys.argv[3]),int(sys.argv[4]); random.seed(seed)
        vn=[unit(tuple(sum(fn[f][i]*norm(cross(sub(V[F[f][1]],V[F[f][0]]),sub(V[F[f][2]],V[F[f][0]]))) for f in vf[v]) for i in range(3))) for v in range(len(V))]
        W=[tuple(V[v][i]+random.gauss(0,level*el)*vn[v][i] for i in range(3)) for v in range(len(V))]
        with open(out,'w') as o:
            o.write(f"OFF\n{len(W)} {len(F)} 0\n"); o.writelines(f"{p[0]!r} {p[1]!r} {p[2]!r}\n" for p in W); o.writelines(f"3 {a} {b} {c}\n" for a,b,c in F)
    c=collections.Counter(min(d,6) for v,d in enumerate(dist) if planar[v] and d is not None)
    print("vertices",len(V),"crease",sum(crease),"planar",sum(planar),"by distance",sorted(c.items()),"median edge",el)
    sys.exit()
if sys.argv[1]=='rms':
    for p in sys.argv[3:]:
        rows=[l.strip().split(',') for l in open(p)][1:]
        k=[float(r[i])*el for v,r in enumerate(rows) if planar[v] and dist[v] in (2,3) and r[0] not in ('','NaN') for i in (0,1)]
        print(f"{p:32s} vertices {len(k)//2}  RMS |k| x L {math.sqrt(sum(x*x for x in k)/len(k)):.5f}")
    sys.exit()
for p in sys.argv[3:]:
    rows=[l.strip().split(',') for l in open(p)][1:]
    by=collections.defaultdict(list)
    for v,r in enumerate(rows):
        if planar[v] and dist[v] is not None and r[0] not in ('','NaN'):
            by[min(dist[v],6)].append(abs(float(r[0]))*el)
    print(f"{p:32s}", "  ".join(f"d{d}{'+' if d==6 else ''} {sum(x)/len(x):.4f}" for d,x in sorted(by.items())))
